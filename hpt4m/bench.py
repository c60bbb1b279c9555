"""Pipeline benchmark: per-stage milliseconds (median, p95) and frames per second over a run, one stage after another
or with the tracker ahead on a second core as serve runs it; and the thermal map's update against its floor, the
least any voxel map must do with the same frames."""

from __future__ import annotations

import time
from functools import lru_cache
from typing import Callable, Iterable, Optional, Sequence

import numpy as np
from numpy.typing import NDArray

from .config import Config
from .engine import Engine
from .geometry import world_camera_pose
from .sources.base import READ_AHEAD, ReadAhead
from .thermal import ThermalMap
from .thermal.sampling import effective_stride, sample_grid, to_world
from .thermal.voxels import column_keys
from .types import Frame


def stage_stats(samples: dict[str, list[float]]) -> dict[str, dict[str, float]]:
    """{stage: [ms, ...]} -> {stage: {median, p95, mean}} in ms."""
    out = {}
    for k, v in samples.items():
        a = np.asarray(v, dtype=np.float64)
        out[k] = {"median": float(np.median(a)), "p95": float(np.percentile(a, 95)), "mean": float(a.mean())} if len(a) else {}
    return out


def people_tracked(result) -> int:
    """How many people a frame's result tracked (one with a pose and no people list: one)."""
    return len(result.track.people) if result.track.people else int(result.pose is not None)


def count_stats(counts: Sequence[int]) -> dict:
    """{median, min, max} of per-frame counts ({} for none)."""
    return {"median": float(np.median(counts)), "min": min(counts), "max": max(counts)} if len(counts) else {}


def bench_engine(engine: Engine, frames: Iterable[Frame], *, warmup: int = 10,
                 progress: Optional[Callable[[], None]] = None, floor: bool = False) -> dict:
    """Step `engine` over pre-read `frames` (source reading is not timed); the first `warmup` are not counted.

    Reports per-stage ms from the engine's own timings, the thermal map's sub-steps, and the pipeline
    fps = 1000 / median total ms (and the achieved fps of the timed loop); cpu_ms, the process CPU time per step
    (every thread of this process: the OOI stage's too, not a tracker child process's), and cpu_fps = 1000 / its
    median, the rate an unshared core would give on a loaded machine; people_tracked: how many people the tracker
    followed per timed frame (median, min, max: the speed of several people is that of the people tracked).
    floor: also time a fresh ThermalMap against `map_update_floor` on the same frames and the poses the engine used
    (`bench_thermal_floor`).
    """
    samples: dict[str, list[float]] = {}
    tracked: list[int] = []  # people tracked in each timed frame (a pose counts as one)
    n = 0
    t_loop = 0.0
    seen: list[tuple[Frame, Optional[NDArray], float]] = []
    for i, f in enumerate(frames):
        t0, c0 = time.perf_counter(), time.process_time()
        r = engine.step(f)
        dt, dc = time.perf_counter() - t0, time.process_time() - c0
        if floor:
            seen.append((f, None if r.pose is None else r.pose.T_camera_head, r.track.confidence))
        if i >= warmup:
            n += 1
            t_loop += dt
            samples.setdefault("cpu_ms", []).append(dc * 1e3)
            tracked.append(people_tracked(r))
            for k, v in r.timings_ms.items():
                samples.setdefault(k, []).append(v)
            for k, v in engine.thermal.last_timings_ms.items():
                samples.setdefault(f"thermal.{k}", []).append(v)
        if progress is not None:
            progress()
    stats = stage_stats(samples)
    med = stats.get("total", {}).get("median")
    res = {
        "frames": n,
        "warmup": warmup,
        "stages_ms": stats,
        "pipeline_fps": (1000.0 / med) if med else None,
        "loop_fps": (n / t_loop) if t_loop > 0 else None,
        "cpu_fps": (1000.0 / stats["cpu_ms"]["median"]) if stats.get("cpu_ms", {}).get("median") else None,
        "people_tracked": count_stats(tracked),
        "pose": engine.config.thermal.pose,
        "occlusion": engine.config.thermal.occlusion,
        "stride": engine.config.thermal.stride,
        "stride_px": effective_stride(engine.config.thermal, seen[0][0].intrinsics if seen else None),
    }
    if floor:
        res["thermal_floor"] = bench_thermal_floor([s[0] for s in seen], [s[1] for s in seen], engine.config,
                                                   confidences=[s[2] for s in seen], warmup=warmup)
    return res


def bench_pipelined(engine: Engine, frames: Sequence[Frame], *, warmup: int = 10,
                    progress: Optional[Callable[[], None]] = None) -> dict:
    """Step `engine` over pre-read `frames` with each frame's head tracked ahead, as `serve` runs it: a read-ahead
    worker (hpt4m.sources.base.ReadAhead, READ_AHEAD frames deep) calls Engine.track_ahead on the next frames
    while this thread steps the one before, so with the tracker in a process of its own (Engine(...,
    tracker_process=True)) the tracking runs on the other core. The figure is the throughput: timed frames per
    wall-clock second from the first timed step to the last (fps), and the CPU seconds per frame of this process
    and of its children (the tracker's, the OOI candidate pass's) over the same span. Per-stage ms as
    bench_engine's (track: the worker's wait for the tracker, outside total)."""
    import psutil

    pending = iter(frames)

    def read() -> Optional[Frame]:
        f = next(pending, None)
        if f is not None:
            engine.track_ahead(f)
        return f

    me = psutil.Process()

    def cpu() -> tuple[float, float]:
        kids = 0.0
        for child in me.children(recursive=True):
            try:
                c = child.cpu_times()
                kids += c.user + c.system
            except psutil.NoSuchProcess:  # a child that ended between the listing and the reading
                pass
        c = me.cpu_times()
        return c.user + c.system, kids

    samples: dict[str, list[float]] = {}
    tracked: list[int] = []
    ahead = ReadAhead(read, READ_AHEAD)
    ahead.start()
    n, t0, c0 = 0, None, (0.0, 0.0)
    try:
        for i in range(len(frames)):
            if i == warmup:
                t0, c0 = time.perf_counter(), cpu()
            f, _, error = ahead.get()
            if error is not None:
                raise error
            r = engine.step(f)
            if i >= warmup:
                n += 1
                tracked.append(people_tracked(r))
                for k, v in r.timings_ms.items():
                    samples.setdefault(k, []).append(v)
            if progress is not None:
                progress()
    finally:
        ahead.stop()
    wall = time.perf_counter() - t0 if t0 is not None else 0.0
    c1 = cpu() if t0 is not None else c0
    return {
        "frames": n,
        "warmup": warmup,
        "read_ahead": READ_AHEAD,
        "stages_ms": stage_stats(samples),
        "fps": n / wall if wall > 0 else None,
        "cpu_ms_per_frame": {"engine_process": (c1[0] - c0[0]) / n * 1e3, "children": (c1[1] - c0[1]) / n * 1e3}
        if n else {},
        "people_tracked": count_stats(tracked),
        "tracker_process": engine.tracker_process,
    }


@lru_cache(maxsize=512)
def _floor_grid(intr, stride: int, phase: int):
    return sample_grid(intr, stride, phase)


def map_update_floor(frame: Frame, stride: int, phase: int, config: Config) -> NDArray[np.int64]:
    """The floor of any voxel-map update: the frame's depth sampled on the map's strided grid (stride, phase),
    unprojected, taken to the world frame, keyed into voxels (column_keys) and made unique. (U,) sorted keys.

    Whatever else a map does (occlusion, heat, colour) comes on top of this, so ThermalMap.update / this is the
    map's overhead factor. The grid is built once per (camera, stride, phase), as the map caches its own.
    """
    cam = config.camera
    g = _floor_grid(frame.intrinsics, stride, phase)
    d = frame.depth.ravel()[g.flat]
    with np.errstate(invalid="ignore"):
        sel = np.flatnonzero((d > max(cam.depth_min, 1e-6)) & (d <= cam.depth_max))
    dv = d[sel]
    x, y, z = to_world(g.ray_x[sel] * dv, g.ray_y[sel] * dv, dv, world_camera_pose(frame, cam.T_world_camera))
    return np.unique(column_keys(x, y, z, config.thermal.voxel_size))


def bench_thermal_floor(frames: Sequence[Frame], poses: Sequence[Optional[NDArray]], config: Config, *,
                        confidences: Optional[Sequence[float]] = None, warmup: int = 10, repeats: int = 1) -> dict:
    """ThermalMap.update against map_update_floor, timed alternately on each frame (a shared, loaded machine
    slows both alike), which goes first swapping every frame (the second finds the frame in cache):
    {update_ms, floor_ms: {median, p95, mean}, ratio: median update / median floor, the same as cpu_* and cpu_ratio
    in process CPU time (time.process_time: unlike wall time, not inflated by the other processes' turns on a loaded
    machine; wall time preempted mid-update charges the longer step more), frames}.

    poses: (4, 4) T_camera_head per frame (None: no pose); the map steps at the frames' own timestamps, the
    floor on the same grid phase the map samples. repeats > 1 replays the frames (the clock keeps advancing).
    The first `warmup` updates (the map filling up) are not timed.
    """
    m = ThermalMap(config.thermal, config.camera)
    conf = list(confidences) if confidences is not None else [1.0] * len(frames)
    up, fl, cup, cfl = [], [], [], []
    k, offset = 0, 0.0
    for _ in range(max(1, repeats)):
        for f, T, c in zip(frames, poses, conf):
            t = f.timestamp + offset
            stride = effective_stride(config.thermal, f.intrinsics)
            phase = k % (stride * stride) if config.thermal.sample_jitter else 0
            steps = [lambda: m.update(f, T, t=t, confidence=c), lambda: map_update_floor(f, stride, phase, config)]
            ms = [(0.0, 0.0), (0.0, 0.0)]
            for j in ((0, 1) if k % 2 == 0 else (1, 0)):
                w0, c0 = time.perf_counter(), time.process_time()
                steps[j]()
                ms[j] = ((time.perf_counter() - w0) * 1e3, (time.process_time() - c0) * 1e3)
            if k >= warmup:
                up.append(ms[0][0]), cup.append(ms[0][1])
                fl.append(ms[1][0]), cfl.append(ms[1][1])
            k += 1
        if frames:
            offset = t - frames[0].timestamp + 1 / 30  # a replay continues the clock
    st = stage_stats({"update_ms": up, "floor_ms": fl, "cpu_update_ms": cup, "cpu_floor_ms": cfl})
    out: dict = {"frames": len(up), **st}
    for name, a, b in (("ratio", "update_ms", "floor_ms"), ("cpu_ratio", "cpu_update_ms", "cpu_floor_ms")):
        out[name] = st[a]["median"] / st[b]["median"] if up and st[b]["median"] > 0 else None
    return out
