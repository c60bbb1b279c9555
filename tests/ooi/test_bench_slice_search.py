"""Speed: one ROI through the ONNX model <= 15 ms, a batched five-level slice search <= 50 ms, classic <= 2 ms.

Timed as the median of repeated calls after a warm-up (the machine is shared, the median resists the
others' bursts); `pytest --benchmark-enable tests/ooi/test_bench_slice_search.py` adds pytest-benchmark's
statistics.
"""

from __future__ import annotations

import time

import cv2
import numpy as np
import pytest

from hpt4m.config import OOIConfig
from hpt4m.ooi.classify import make_classifier
from hpt4m.ooi.slice_search import slice_search
from hpt4m.thermal.slicing import ROI

H, W = 480, 640
LEVELS = (100.0, 80.0, 60.0, 40.0, 20.0)


def frame_and_view():
    img = np.full((H, W, 3), 140, dtype=np.uint8)
    cv2.circle(img, (300, 240), 30, (220, 20, 20), -1)
    cv2.rectangle(img, (350, 180), (375, 290), (20, 160, 30), -1)
    boxes = {lv: (300 - int(lv), 240 - int(lv), 300 + int(lv) + 10, 240 + int(lv)) for lv in LEVELS}

    class View:
        def cut(self, lv):
            u0, v0, u1, v1 = boxes[lv]
            return [ROI(boxes[lv], np.ones((v1 - v0, u1 - u0), bool), np.zeros(3), 1.0, 10, lv)]

    return img, View()


def median_ms(fn, n: int = 15) -> float:
    for _ in range(3):
        fn()
    ts = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        ts.append((time.perf_counter() - t0) * 1e3)
    return float(np.median(ts))


@pytest.fixture(scope="module")
def onnx_clf(request):
    from hpt4m.config import STATIC_DIR

    SHIPPED_MODEL = STATIC_DIR / "models" / "ooi.onnx"
    # the shipped model when there is one (no training run); else conftest's tiny one, the same network
    model = SHIPPED_MODEL if SHIPPED_MODEL.is_file() else request.getfixturevalue("tiny_model")
    return make_classifier(OOIConfig(classifier="onnx", model=str(model)))


def test_onnx_one_roi(onnx_clf, benchmark):
    img, view = frame_and_view()
    crop = img[180:300, 240:380]
    ms = median_ms(lambda: onnx_clf.classify(crop))
    benchmark(onnx_clf.classify, crop)
    assert ms <= 15.0, f"one ROI took {ms:.1f} ms (target 15 ms)"


def test_onnx_five_level_slice_search(onnx_clf, benchmark):
    img, view = frame_and_view()
    run = lambda: slice_search(view, img, onnx_clf, levels=LEVELS)  # noqa: E731
    assert len(run().table()) == 5
    ms = median_ms(run)
    benchmark(run)
    assert ms <= 50.0, f"five-level slice search took {ms:.1f} ms (target 50 ms)"


def test_classic_one_roi(benchmark):
    clf = make_classifier(OOIConfig(classifier="classic"))
    img, _ = frame_and_view()
    crop = img[180:300, 240:380]
    ms = median_ms(lambda: clf.classify(crop), n=50)
    benchmark(clf.classify, crop)
    assert ms <= 2.0, f"classic classifier took {ms:.2f} ms (target 2 ms)"
