"""Pipeline benchmark: per-stage milliseconds (median, p95) and frames per second over a run."""

from __future__ import annotations

import time
from typing import Callable, Iterable, Optional

import numpy as np

from .engine import Engine
from .types import Frame


def stage_stats(samples: dict[str, list[float]]) -> dict[str, dict[str, float]]:
    """{stage: [ms, ...]} -> {stage: {median, p95, mean}} in ms."""
    out = {}
    for k, v in samples.items():
        a = np.asarray(v, dtype=np.float64)
        out[k] = {"median": float(np.median(a)), "p95": float(np.percentile(a, 95)), "mean": float(a.mean())} if len(a) else {}
    return out


def bench_engine(engine: Engine, frames: Iterable[Frame], *, warmup: int = 10,
                 progress: Optional[Callable[[], None]] = None) -> dict:
    """Step `engine` over pre-read `frames` (source reading is not timed); the first `warmup` are not counted.

    Reports per-stage ms from the engine's own timings, the thermal map's sub-steps, and the pipeline
    fps = 1000 / median total ms (and the achieved fps of the timed loop).
    """
    samples: dict[str, list[float]] = {}
    n = 0
    t_loop = 0.0
    for i, f in enumerate(frames):
        t0 = time.perf_counter()
        r = engine.step(f)
        dt = time.perf_counter() - t0
        if i >= warmup:
            n += 1
            t_loop += dt
            for k, v in r.timings_ms.items():
                samples.setdefault(k, []).append(v)
            for k, v in engine.thermal.last_timings_ms.items():
                samples.setdefault(f"thermal.{k}", []).append(v)
        if progress is not None:
            progress()
    stats = stage_stats(samples)
    med = stats.get("total", {}).get("median")
    return {
        "frames": n,
        "warmup": warmup,
        "stages_ms": stats,
        "pipeline_fps": (1000.0 / med) if med else None,
        "loop_fps": (n / t_loop) if t_loop > 0 else None,
        "pose": engine.config.thermal.pose,
        "occlusion": engine.config.thermal.occlusion,
        "stride": engine.config.thermal.stride,
    }
