"""Speed of the simulator: a 640x480 frame of search-room (sensor model, iris and truth included)."""

import itertools
import time

from hpt4m.sim import Simulator, load_scene


def test_bench_render_search_room(benchmark):
    sim = Simulator(load_scene("search-room"))
    sim.frame(0)
    counter = itertools.count(1)
    times = []

    def step():
        t0 = time.perf_counter()
        f = sim.frame(next(counter))
        times.append(time.perf_counter() - t0)
        return f

    f = benchmark.pedantic(step, rounds=30, iterations=1, warmup_rounds=2)
    assert f.color.shape == (480, 640, 3)
    ms = sorted(times)[len(times) // 2] * 1000
    print(f"\nsearch-room 640x480: median {ms:.1f} ms per frame ({1000 / ms:.1f} fps)")
