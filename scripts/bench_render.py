"""CPU and wall ms per Simulator.frame of a still camera against a moving one, timed alternately in one process.

    .venv/bin/python scripts/bench_render.py [--frames 60] [--still search-room] [--moving search-room-moving]
                                             [--profile] [--size 640x480]

Frames i = 1..N of each scene are rendered in turn (still i, moving i, still i+1, ...), so a shared machine's load
falls on both alike; the figure to read is the ratio of medians. --profile prints where a moving frame's time goes
(cProfile, cumulative, over a second pass of the moving scene's frames).
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import statistics
import time

from hpt4m_app.threads import limit_blas_threads

limit_blas_threads()  # as the CLI runs: one BLAS thread (OpenBLAS's pool fights Open3D's on 2 cores)

from hpt4m.sim import Simulator, load_scene  # noqa: E402


def timed(sim: Simulator, i: int) -> tuple[float, float]:
    """(CPU ms, wall ms) of sim.frame(i)."""
    c0, w0 = time.process_time(), time.perf_counter()
    sim.frame(i)
    return (time.process_time() - c0) * 1000, (time.perf_counter() - w0) * 1000


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--frames", type=int, default=60)
    ap.add_argument("--still", default="search-room")
    ap.add_argument("--moving", default="search-room-moving")
    ap.add_argument("--size", default="640x480", help="WIDTHxHEIGHT of the render")
    ap.add_argument("--profile", action="store_true", help="profile the moving scene's frames afterwards")
    ap.add_argument("--sort", default="cumulative", help="the profile's order (a pstats key: cumulative, tottime, ...)")
    a = ap.parse_args()
    w, h = (int(x) for x in a.size.split("x"))
    sims = {n: Simulator(load_scene(n), width=w, height=h) for n in (a.still, a.moving)}
    for s in sims.values():
        s.frame(0)  # warm-up: the still camera's cached static cast, the iris gain of frame 0
    cpu: dict[str, list[float]] = {n: [] for n in sims}
    wall: dict[str, list[float]] = {n: [] for n in sims}
    for i in range(1, a.frames + 1):
        for n, s in sims.items():
            c, wl = timed(s, i)
            cpu[n].append(c)
            wall[n].append(wl)
    med = {n: (statistics.median(cpu[n]), statistics.median(wall[n])) for n in sims}
    for n in sims:
        print(f"{n:24s} {w}x{h}: median CPU {med[n][0]:6.1f} ms, wall {med[n][1]:6.1f} ms per frame ({a.frames} frames)")
    print(f"moving / still: CPU {med[a.moving][0] / med[a.still][0]:.2f}x, wall {med[a.moving][1] / med[a.still][1]:.2f}x")
    if a.profile:
        s = Simulator(load_scene(a.moving), width=w, height=h)
        s.frame(0)
        pr = cProfile.Profile()
        pr.enable()
        for i in range(1, a.frames + 1):
            s.frame(i)
        pr.disable()
        pstats.Stats(pr).sort_stats(a.sort).print_stats(35)


if __name__ == "__main__":
    main()
