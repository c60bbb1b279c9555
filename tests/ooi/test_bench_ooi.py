"""Classifier speed: one ROI by ONNX <= 15 ms, five slice levels batched <= 50 ms, classic <= 2 ms.

Budgets are checked on the median of repeated runs; the two cores are shared with other work,
so a burst of it is waited out by taking the best of three such medians (a model that is slow
stays slow in all three). With `--benchmark-enable` pytest-benchmark also reports full statistics.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from hpt4m.ooi import ClassicClassifier, OnnxClassifier
from hpt4m.sim.render import render_object_crop


def median_ms(fn, n: int = 30, tries: int = 3) -> float:
    fn()  # warm-up
    medians = []
    for _ in range(tries):
        ts = []
        for _ in range(n):
            t0 = time.perf_counter()
            fn()
            ts.append(time.perf_counter() - t0)
        medians.append(float(np.median(ts) * 1000))
    return min(medians)


@pytest.fixture(scope="module")
def roi():
    return render_object_crop("drill", size=(120, 140), distance=0.7, azimuth_deg=40)


@pytest.fixture(scope="module")
def five_levels(roi):
    """The crops a five-level slice search sends: the same ROI cut tighter and tighter."""
    h, w = roi.shape[:2]
    return [roi[int(h * f):h - int(h * f), int(w * f):w - int(w * f)] for f in (0.0, 0.05, 0.1, 0.15, 0.2)]


@pytest.fixture(scope="module")
def onnx_clf(any_model):
    return OnnxClassifier(any_model, threads=2)


def test_bench_onnx_one_roi(benchmark, onnx_clf, roi):
    benchmark(onnx_clf.classify, roi)
    ms = median_ms(lambda: onnx_clf.classify(roi))
    assert ms <= 15.0, f"ONNX classify of one ROI took {ms:.1f} ms (budget 15 ms)"


def test_bench_onnx_five_levels(benchmark, onnx_clf, five_levels):
    benchmark(onnx_clf.classify_batch, five_levels)
    ms = median_ms(lambda: onnx_clf.classify_batch(five_levels), n=15)
    assert ms <= 50.0, f"ONNX classify_batch of 5 crops took {ms:.1f} ms (budget 50 ms)"


def test_bench_classic_one_roi(benchmark, roi):
    clf = ClassicClassifier()
    benchmark(clf.classify, roi)
    ms = median_ms(lambda: clf.classify(roi), n=100)
    assert ms <= 2.0, f"classic classify of one ROI took {ms:.2f} ms (budget 2 ms)"
