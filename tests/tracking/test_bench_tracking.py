"""Benchmarks of the trackers on one 640x480 frame (run with --benchmark-enable; no timing asserts)."""

from __future__ import annotations

import itertools

import cv2

from hpt4m.tracking import make_tracker


def test_bench_helmet_update(benchmark, sweep_frames, tracker_cfg):
    cv2.setNumThreads(1)  # the target is one core
    tr = make_tracker(tracker_cfg)
    frames = itertools.cycle(sweep_frames[:8])
    r = benchmark(lambda: tr.update(next(frames)))
    assert r.pose is not None
