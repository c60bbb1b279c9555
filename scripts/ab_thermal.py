"""ThermalMap.update of an earlier revision against the working tree's, on the same frames, timed alternately in one
process (with the floor of any map update), and their outputs compared frame by frame.

    .venv/bin/python scripts/ab_thermal.py [--base REV] [--scene bench] [--start 60] [--frames 120] [--rounds 3]
                                           [--people]

The engine of REV (default HEAD) is taken out of git (`git archive REV hpt4m`) into a temporary folder as the package
`hpt4m_base`, so both maps run in this interpreter and a shared machine's load falls on both alike: the figure to
read is new / base, the ratio of the CPU medians. Each frame runs the new map, the base map and the floor in an
order that reverses every frame (the second to run finds the frame in cache). The simulator's poses feed both;
--people gives every person of a several-people scene their own layer (PersonHead), as the engine does. Printed:
the CPU medians, each map against the floor, new / base, and how many frames' outputs (points, heat, colours,
body pixels, heated voxels) differ.
"""

from __future__ import annotations

import argparse
import importlib
import re
import subprocess
import sys
import tarfile
import tempfile
import time
from io import BytesIO
from pathlib import Path

import numpy as np

from hpt4m_app.threads import limit_blas_threads

limit_blas_threads()  # as the CLI runs

from hpt4m.bench import map_update_floor  # noqa: E402
from hpt4m.config import Config  # noqa: E402
from hpt4m.sim import Simulator, load_scene  # noqa: E402
from hpt4m.thermal import ThermalMap  # noqa: E402
from hpt4m.thermal.map import PersonHead  # noqa: E402
from hpt4m.thermal.sampling import effective_stride  # noqa: E402

REPO = Path(__file__).resolve().parents[1]


def base_package(rev: str, folder: Path):
    """Import the engine of git revision `rev` as `hpt4m_base` (from an archive extracted into `folder`)."""
    data = subprocess.run(["git", "-C", str(REPO), "archive", rev, "hpt4m"], check=True, capture_output=True).stdout
    with tarfile.open(fileobj=BytesIO(data)) as tar:
        tar.extractall(folder, filter="data")
    (folder / "hpt4m").rename(folder / "hpt4m_base")
    # the registries name their built-ins "hpt4m.module:attribute": point those at the base package too (the
    # shipped files, hpt4m.configs and hpt4m.static, stay the working tree's)
    for path in (folder / "hpt4m_base").rglob("*.py"):
        text = path.read_text()
        moved = re.sub(r'"hpt4m\.([\w.]+):', r'"hpt4m_base.\1:', text)
        if moved != text:
            path.write_text(moved)
    sys.path.insert(0, str(folder))
    return importlib.import_module("hpt4m_base.thermal"), importlib.import_module("hpt4m_base.config")


def same(a, b) -> bool:
    return (np.array_equal(a.points_world, b.points_world) and np.array_equal(a.point_heat, b.point_heat)
            and np.array_equal(a.point_colors, b.point_colors) and np.array_equal(a.body_uv, b.body_uv)
            and a.n_heated == b.n_heated)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", default="HEAD", help="the git revision to compare with")
    ap.add_argument("--scene", default="bench")
    ap.add_argument("--start", type=int, default=60, help="first frame")
    ap.add_argument("--frames", type=int, default=120)
    ap.add_argument("--rounds", type=int, default=3, help="passes over the frames (the clock keeps advancing)")
    ap.add_argument("--people", action="store_true", help="a layer per person of a several-people scene")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        base_thermal, base_config = base_package(args.base, Path(tmp))
        sim = Simulator(load_scene(args.scene))
        frames = [sim.frame(i) for i in range(args.start, args.start + args.frames)]
        cfg, bcfg = Config(), base_config.Config()
        maps = (ThermalMap(cfg.thermal, cfg.camera), base_thermal.ThermalMap(bcfg.thermal, bcfg.camera))
        heads = (PersonHead, importlib.import_module("hpt4m_base.thermal.map").PersonHead)
        stride = effective_stride(cfg.thermal, frames[0].intrinsics)
        cpu: tuple[list, list, list] = ([], [], [])
        t, differ = 0.0, 0
        for _ in range(args.rounds):
            for k, f in enumerate(frames):
                t += 1 / 30
                people = None
                T = f.truth.T_camera_head
                if args.people:
                    people = [(p.index, p.T_camera_head if p.head_visible else None) for p in f.truth.people]
                    T = next((T_ for _, T_ in people if T_ is not None), None)
                phase = maps[0]._n_updates % (stride * stride)  # the grid phase the map samples this update
                out = {}
                for j in ((0, 1, 2) if k % 2 else (2, 1, 0)):
                    c0 = time.process_time()
                    if j < 2:
                        ph = None if people is None else [heads[j](i, T_) for i, T_ in people]
                        out[j] = maps[j].update(f, T, t=t, people=ph)
                    else:
                        map_update_floor(f, stride, phase, cfg)
                    cpu[j].append(time.process_time() - c0)
                differ += not same(out[0], out[1])
        new, base, floor = (float(np.median(c)) * 1e3 for c in cpu)
        n = args.rounds * len(frames)
        print(f"{args.scene}{' (people)' if args.people else ''}: new {new:.2f} ms ({new / floor:.2f}x the floor), "
              f"{args.base} {base:.2f} ms ({base / floor:.2f}x), floor {floor:.2f} ms (CPU medians of {n} updates); "
              f"new / {args.base} {new / base:.3f}; outputs differ on {differ} of {n} frames")


if __name__ == "__main__":
    main()
