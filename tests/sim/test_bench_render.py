"""Speed of the simulator: a 640x480 frame of search-room (sensor model, iris and truth included), still and moving."""

import itertools
import time

from hpt4m.sim import Simulator, load_scene


def bench_frames(benchmark, sim, *, rounds: int, warmup: int, every: int = 1):
    """Time sim.frame over frames every, 2 * every, ... (frame 0 rendered first, outside the timing): returns the
    last frame and the median ms per frame."""
    sim.frame(0)
    counter = itertools.count(1)
    times = []

    def step():
        t0 = time.perf_counter()
        f = sim.frame(next(counter) * every)
        times.append(time.perf_counter() - t0)
        return f

    f = benchmark.pedantic(step, rounds=rounds, iterations=1, warmup_rounds=warmup)
    return f, sorted(times)[len(times) // 2] * 1000


def test_bench_render_search_room(benchmark):
    f, ms = bench_frames(benchmark, Simulator(load_scene("search-room")), rounds=30, warmup=2)
    assert f.color.shape == (480, 640, 3)
    print(f"\nsearch-room 640x480: median {ms:.1f} ms per frame ({1000 / ms:.1f} fps)")


def _bench_head(benchmark, head):
    """face-sweep (subject 1.1 m away, the head ~90 px tall) with the given head, frames 7, 14, ... 210."""
    sim = Simulator(load_scene("face-sweep", overrides={"subject": {"head": head}}))
    f, ms = bench_frames(benchmark, sim, rounds=30, warmup=2, every=7)
    assert f.truth.helmet_visible
    print(f"\nface-sweep 640x480, head={head}: median {ms:.1f} ms per frame ({1000 / ms:.1f} fps)")


def test_bench_render_face_head(benchmark):
    _bench_head(benchmark, "face")


def test_bench_render_helmet_head_same_scene(benchmark):
    _bench_head(benchmark, "helmet")


def test_bench_render_moving_camera(benchmark):
    """search-room-moving: the same room seen from a camera driving along the wall, its static view made anew every
    frame (scripts/bench_render.py times it against search-room alternately, for the ratio)."""
    sim = Simulator(load_scene("search-room-moving"))
    f, ms = bench_frames(benchmark, sim, rounds=30, warmup=2)
    assert f.color.shape == (480, 640, 3) and sim.view.cast_share < 0.1
    print(f"\nsearch-room-moving 640x480: median {ms:.1f} ms per frame ({1000 / ms:.1f} fps)")
