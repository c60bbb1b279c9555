"""hpt4m.bench: the floor of a map update has a known answer; the floor benchmark times both on the same frames."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hpt4m.bench import bench_engine, bench_thermal_floor, map_update_floor
from hpt4m.config import Config
from hpt4m.engine import Engine
from hpt4m.thermal import ThermalMap
from tests.thermal.thermal_scenes import head_looking_at, pixel_point, wall_frame


def _wall_voxels(W: int, H: int, stride: int, z: float, vs: float) -> int:
    """Voxels a flat wall at depth z fills when sampled every `stride` pixels: columns x rows of voxel cells
    between the extreme sampled rays (the samples lie closer than a voxel, so every cell between is hit)."""
    f = wall_frame(W=W, H=H, wall_z=z)
    intr = f.intrinsics
    xs = (np.arange(0, W, stride) - intr.cx) / intr.fx * z
    ys = (np.arange(0, H, stride) - intr.cy) / intr.fy * z
    assert abs(xs[1] - xs[0]) < vs and abs(ys[1] - ys[0]) < vs
    n = lambda a: math.floor(np.float32(a.max()) / np.float32(vs)) - math.floor(np.float32(a.min()) / np.float32(vs)) + 1
    return n(xs) * n(ys)


@pytest.mark.parametrize("W, H, stride", [(640, 480, 4), (1280, 720, 7)])
def test_the_floor_keys_every_voxel_of_a_wall_once(W, H, stride):
    cfg = Config()
    keys = map_update_floor(wall_frame(W=W, H=H, wall_z=2.0), stride, 0, cfg)
    assert len(keys) == _wall_voxels(W, H, stride, 2.0, cfg.thermal.voxel_size)
    assert np.all(np.diff(keys) > 0)  # unique and sorted


def test_the_floor_drops_what_the_map_drops():
    cfg = Config()
    f = wall_frame(wall_z=2.0)
    f.depth[:240] = 0.0  # no return on the top half
    f.depth[240:, :320] = cfg.camera.depth_max + 1.0  # beyond range on the bottom left
    keys = map_update_floor(f, 4, 0, cfg)
    m = ThermalMap(cfg.thermal, cfg.camera)
    u = m.update(f, None)
    assert len(keys) == len(m) and len(u.points_world) == 60 * 80  # the bottom-right quarter's grid points


def test_the_floor_benchmark_times_the_map_on_the_same_frames_alternately():
    cfg = Config()
    T = head_looking_at(np.array([-0.8, -0.2, 1.5]), pixel_point(320, 240, 3.0))
    frames = [wall_frame(t=i / 30, index=i) for i in range(8)]
    res = bench_thermal_floor(frames, [T] * 8, cfg, warmup=2, repeats=2)
    assert res["frames"] == 2 * 8 - 2
    for k in ("update_ms", "floor_ms", "cpu_update_ms", "cpu_floor_ms"):
        assert set(res[k]) == {"median", "p95", "mean"} and res[k]["median"] >= 0
    assert res["ratio"] == pytest.approx(res["update_ms"]["median"] / res["floor_ms"]["median"])
    assert res["cpu_ratio"] == pytest.approx(res["cpu_update_ms"]["median"] / res["cpu_floor_ms"]["median"])


def test_bench_engine_reports_the_scaled_stride_and_the_floor():
    cfg = Config()
    cfg.thermal.pose = "truth"
    cfg.ooi.stage = False
    from hpt4m.sim import Simulator, load_scene

    sim = Simulator(load_scene("two-balls"), width=848, height=480)  # RealSense's mode: stride 4 grows to 5
    frames = [sim.frame(i) for i in range(4)]
    eng = Engine(cfg)
    try:
        res = bench_engine(eng, frames, warmup=1, floor=True)
    finally:
        eng.close()
    assert res["frames"] == 3 and res["stride"] == 4 and res["stride_px"] == 5
    assert res["people_tracked"] == {"median": 1.0, "min": 1, "max": 1}
    assert res["thermal_floor"]["frames"] == 3 and res["cpu_fps"] > 0
    assert {"thermal.unproject", "thermal.integrate", "thermal.envelope", "thermal.induce", "cpu_ms"} <= set(res["stages_ms"])


def test_bench_engine_counts_the_people_it_timed():
    """Several people's speed is that of the people tracked: bench says how many each timed frame had."""
    cfg = Config()
    cfg.thermal.pose = "truth"
    cfg.ooi.stage = False
    from hpt4m.sim import Simulator, load_scene

    sim = Simulator(load_scene("duo-search-room"), width=160, height=120)
    frames = [sim.frame(i) for i in range(60, 63)]
    eng = Engine(cfg)
    try:
        res = bench_engine(eng, frames, warmup=1)
    finally:
        eng.close()
    assert res["people_tracked"] == {"median": 2.0, "min": 2, "max": 2}


def test_bench_pipelined_tracks_ahead_in_the_tracker_process():
    """--pipelined: each frame tracked ahead on the read-ahead worker by the tracker's own process, as serve runs
    it; the throughput and each process's CPU a frame are reported, and the child did the tracking."""
    from hpt4m.bench import bench_pipelined
    from hpt4m.sim import Simulator, load_scene

    cfg = Config()
    cfg.ooi.stage = False
    sim = Simulator(load_scene("bench"))
    frames = [sim.frame(i) for i in range(8)]  # the helmet tracked on every frame
    eng = Engine(cfg, tracker_process=True)
    try:
        res = bench_pipelined(eng, frames, warmup=2)
    finally:
        eng.close()
    assert res["frames"] == 6 and res["fps"] > 0 and res["tracker_process"]
    assert res["people_tracked"]["max"] == 1 and res["stages_ms"]["track"]["median"] > 0
    assert res["cpu_ms_per_frame"]["children"] > 0  # the tracker's process did the tracking
