"""Benchmarks of the OOI classifiers (targets: one ROI by ONNX <= 15 ms, a batched five-level slice search
<= 50 ms, classic <= 2 ms on this machine).

They time real work only with `pytest --benchmark-enable tests/ooi/test_bench_slice_search.py`; without it each
runs once as a test of the same code path. They assert what the calls return, never how long they took: a timed
assertion would test the machine's load, not the code.
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from hpt4m.config import OOIConfig
from hpt4m.ooi.classify import make_classifier
from hpt4m.ooi.slice_search import slice_search
from hpt4m.sim.render import render_object_crop
from hpt4m.types import ROI
from tests.helpers import SHIPPED_MODEL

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


def check_scores(scores: dict, classes: list[str]) -> None:
    assert set(scores) == set(classes)
    assert abs(sum(scores.values()) - 1.0) < 1e-3


@pytest.fixture(scope="module")
def onnx_clf():
    return make_classifier(OOIConfig(classifier="onnx", model=str(SHIPPED_MODEL)))  # it always ships: no training run


@pytest.fixture(scope="module")
def drill_roi():
    return render_object_crop("drill", size=(120, 140), distance=0.7, azimuth_deg=40)


def test_onnx_one_roi(onnx_clf, drill_roi, benchmark):
    check_scores(benchmark(onnx_clf.classify, drill_roi), onnx_clf.classes)


def test_onnx_batch_of_five_crops(onnx_clf, drill_roi, benchmark):
    h, w = drill_roi.shape[:2]
    crops = [drill_roi[int(h * f):h - int(h * f), int(w * f):w - int(w * f)] for f in (0.0, 0.05, 0.1, 0.15, 0.2)]
    out = benchmark(onnx_clf.classify_batch, crops)
    assert len(out) == 5
    for s in out:
        check_scores(s, onnx_clf.classes)


def test_onnx_five_level_slice_search(onnx_clf, benchmark):
    img, view = frame_and_view()
    result = benchmark(lambda: slice_search(view, img, onnx_clf, levels=LEVELS))
    assert len(result.table()) == 5


def test_classic_one_roi(benchmark):
    clf = make_classifier(OOIConfig(classifier="classic"))
    img, _ = frame_and_view()
    check_scores(benchmark(clf.classify, img[180:300, 240:380]), clf.classes)
