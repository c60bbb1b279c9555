"""The classifier interface: crop checks, masks, batches and the factory."""

from __future__ import annotations

import numpy as np
import pytest

from hpt4m.config import load_config
from hpt4m.ooi import BACKGROUND, ClassicClassifier, CropError, OnnxClassifier, make_classifier
from hpt4m.sim.render import render_object_crop


@pytest.mark.parametrize("shape", [(0, 0, 3), (1, 1, 3), (1, 40, 3), (40, 3, 3)])
def test_empty_and_tiny_crops_are_refused(shape):
    with pytest.raises(CropError, match="too small"):
        ClassicClassifier().classify(np.zeros(shape, np.uint8))


@pytest.mark.parametrize("crop", [np.zeros((20, 20), np.uint8), np.zeros((20, 20, 4), np.uint8), np.zeros((20, 20, 3), np.float32)])
def test_wrong_image_kinds_are_refused(crop):
    with pytest.raises(CropError, match=r"expected an \(H, W, 3\) uint8 RGB image"):
        ClassicClassifier().classify(crop)


def test_mask_must_match_crop():
    with pytest.raises(CropError, match="mask"):
        ClassicClassifier().classify(np.zeros((20, 20, 3), np.uint8), mask=np.ones((10, 10), bool))
    with pytest.raises(CropError, match="2 crops but 1 masks"):
        ClassicClassifier().classify_batch([np.zeros((20, 20, 3), np.uint8)] * 2, masks=[None])


def test_mask_greys_out_the_object():
    ball = render_object_crop("red_ball", size=(96, 96), distance=0.6)
    clf = ClassicClassifier()
    assert max(clf.classify(ball).items(), key=lambda kv: kv[1])[0] == "red_ball"
    none = np.zeros((96, 96), bool)
    assert max(clf.classify(ball, mask=none).items(), key=lambda kv: kv[1])[0] == BACKGROUND


def test_batch_equals_one_by_one_and_empty_batch():
    clf = ClassicClassifier()
    crops = [render_object_crop(c, size=(80, 100), distance=0.7) for c in ("red_ball", "green_bottle", "drill")]
    assert clf.classify_batch(crops) == [clf.classify(c) for c in crops]
    assert clf.classify_batch([]) == []


def test_factory_builds_the_configured_classifier(any_model):
    cfg = load_config()
    assert isinstance(make_classifier(cfg.ooi), ClassicClassifier)
    cfg = load_config(overrides={"ooi": {"classifier": "onnx", "model": str(any_model)}})
    clf = make_classifier(cfg.ooi)
    assert isinstance(clf, OnnxClassifier) and BACKGROUND in clf.classes


def test_classifiers_do_not_import_torch():
    import subprocess
    import sys

    code = ("import sys, numpy as np; from hpt4m.ooi import make_classifier, OnnxClassifier; "
            "from hpt4m.config import load_config; make_classifier(load_config().ooi).classify(np.zeros((9, 9, 3), np.uint8)); "
            "assert 'torch' not in sys.modules, 'torch imported'")
    subprocess.run([sys.executable, "-c", code], check=True)
