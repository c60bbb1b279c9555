"""Speed of the face tracker on 640x480 face-sweep frames (pytest-benchmark; disabled by default: run with
--benchmark-enable). Target: 8 ms a frame, median, on 2 cores."""

from __future__ import annotations

import itertools

import pytest

from hpt4m.config import SCENES_DIR

from .conftest import make_face_tracker


@pytest.fixture(scope="module")
def sweep_frames():
    from hpt4m.sources import open_source

    if not (SCENES_DIR / "face-sweep.yaml").is_file():
        pytest.skip("the face-sweep scene is not in this checkout")
    src = open_source("synthetic:face-sweep")
    frames = [src.read() for _ in range(30)]  # the subject faces the camera and starts to turn
    src.close()
    return frames


def test_bench_face_tracker(benchmark, sweep_frames):
    tracker = make_face_tracker()
    for f in sweep_frames[:5]:
        tracker.update(f)
    frames = itertools.cycle(sweep_frames[5:] + sweep_frames[:5])
    res = benchmark.pedantic(lambda: tracker.update(next(frames)), rounds=25, iterations=1)
    assert res.pose is not None
