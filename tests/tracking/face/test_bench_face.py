"""Speed of the face tracker on 640x480 face-sweep frames (pytest-benchmark; disabled by default: run with
--benchmark-enable). Target: 8 ms a frame, median, on 2 cores."""

from __future__ import annotations

import itertools

import pytest

from tests.helpers import synthetic_frames

from .conftest import make_face_tracker


@pytest.fixture(scope="module")
def face_sweep_frames():
    return synthetic_frames("face-sweep", n=30)  # the subject faces the camera and starts to turn


def test_bench_face_tracker(benchmark, face_sweep_frames):
    tracker = make_face_tracker()
    for f in face_sweep_frames[:5]:
        tracker.update(f)
    frames = itertools.cycle(face_sweep_frames[5:] + face_sweep_frames[:5])
    res = benchmark.pedantic(lambda: tracker.update(next(frames)), rounds=25, iterations=1)
    assert res.pose is not None
