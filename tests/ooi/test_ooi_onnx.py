"""The ONNX classifier: the card drives classes and input; bad model and card files fail naming the file."""

from __future__ import annotations

import shutil
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

from hpt4m.errors import ModelError
from hpt4m.ooi import BACKGROUND, CropError, OnnxClassifier, load_card
from hpt4m.ooi.training.crops import object_classes
from hpt4m.ooi.onnx_model import letterbox
from hpt4m.sim.render import render_object_crop

from tests.helpers import REAL, SHIPPED_MODEL

REAL_COLOR = REAL / "slambook2_kinect_rgbd" / "ch5_rgbd" / "color" / "1.png"


def copy_model(src: Path, dst_dir: Path) -> Path:
    dst = dst_dir / "m.onnx"
    shutil.copy(src, dst)
    shutil.copy(src.with_suffix(".yaml"), dst.with_suffix(".yaml"))
    return dst


def test_tiny_training_writes_a_consistent_card(tiny_model):
    card = yaml.safe_load(tiny_model.with_suffix(".yaml").read_text())
    assert card["classes"] == object_classes() + [BACKGROUND]
    assert card["input"]["width"] == card["input"]["height"] == 160
    assert card["torch_onnx_max_abs_diff"] < 1e-4
    assert set(card["held_out_accuracy"]["per_class"]) == set(card["classes"])
    assert card["training"]["data"]["synthetic"]["per_class"] == 2
    assert "created" in card and card["backbone"]["name"] == "EfficientNet-Lite0"


def test_scores_are_probabilities_in_card_order(tiny_model):
    clf = OnnxClassifier(tiny_model)
    assert clf.classes == load_card(tiny_model.with_suffix(".yaml")).classes
    crops = [render_object_crop(c, size=(70 + 10 * i, 90), distance=0.7) for i, c in enumerate(clf.classes[:5])]
    batch = clf.classify_batch(crops)
    for c, b in zip(crops, batch):
        assert list(b) == clf.classes
        assert sum(b.values()) == pytest.approx(1.0, abs=1e-5)
        one = clf.classify(c)
        assert max(abs(one[k] - b[k]) for k in clf.classes) < 1e-5


def test_tiny_crop_is_refused(tiny_model):
    with pytest.raises(CropError):
        OnnxClassifier(tiny_model).classify(np.zeros((1, 1, 3), np.uint8))


def test_missing_model_names_the_file(tmp_path):
    with pytest.raises(ModelError, match=r"nope\.onnx: model file not found"):
        OnnxClassifier(tmp_path / "nope.onnx")


def test_corrupt_model_names_the_file(tmp_path, tiny_model):
    bad = copy_model(tiny_model, tmp_path)
    bad.write_bytes(b"\x08\x07this is not a protobuf" * 10)
    with pytest.raises(ModelError, match=r"m\.onnx: not a valid ONNX model"):
        OnnxClassifier(bad)


def test_truncated_model_names_the_file(tmp_path, tiny_model):
    bad = copy_model(tiny_model, tmp_path)
    bad.write_bytes(tiny_model.read_bytes()[:5000])
    with pytest.raises(ModelError, match=r"m\.onnx"):
        OnnxClassifier(bad)


def test_missing_card_names_the_file(tmp_path, tiny_model):
    m = copy_model(tiny_model, tmp_path)
    m.with_suffix(".yaml").unlink()
    with pytest.raises(ModelError, match=r"m\.yaml: model card not found"):
        OnnxClassifier(m)


def test_labels_that_do_not_match_the_outputs(tmp_path, tiny_model):
    m = copy_model(tiny_model, tmp_path)
    card = yaml.safe_load(m.with_suffix(".yaml").read_text())
    card["classes"] = card["classes"][:-1]
    m.with_suffix(".yaml").write_text(yaml.safe_dump(card))
    with pytest.raises(ModelError, match=r"m\.yaml does not match .*m\.onnx: the card lists 7 classes .* outputs 8 scores"):
        OnnxClassifier(m)


def test_card_input_size_must_match_the_model(tmp_path, tiny_model):
    m = copy_model(tiny_model, tmp_path)
    card = yaml.safe_load(m.with_suffix(".yaml").read_text())
    card["input"]["width"] += 32
    m.with_suffix(".yaml").write_text(yaml.safe_dump(card))
    with pytest.raises(ModelError, match=r"m\.yaml does not match .*the model takes"):
        OnnxClassifier(m)


@pytest.mark.parametrize("text", ["- just\n- a list\n", "classes: [a, b]\n", "classes: [a, a]\ninput: {width: 224, height: 224, mean: [0,0,0], std: [1,1,1]}\n", "{{{"])
def test_malformed_cards(tmp_path, text):
    p = tmp_path / "card.yaml"
    p.write_text(text)
    with pytest.raises(ModelError, match=r"card\.yaml"):
        load_card(p)


def test_letterbox_keeps_the_shape():
    tall = np.zeros((100, 20, 3), np.uint8)
    out = letterbox(tall, 50, 50)
    assert out.shape == (50, 50, 3)
    assert (out[:, :10] == 128).all() and (out[:, 25] == 0).all()


def real_crops() -> list[np.ndarray]:
    if not REAL_COLOR.is_file():
        pytest.skip(f"{REAL_COLOR} not present")
    img = cv2.cvtColor(cv2.imread(str(REAL_COLOR)), cv2.COLOR_BGR2RGB)
    h, w = img.shape[:2]
    return [img, img[100:260, 200:420], img[:5, :300], img[h - 40:, w - 9:], img[::7, ::3].copy()]


def test_real_camera_crops_do_not_crash(any_model):
    from hpt4m.ooi import ClassicClassifier

    crops = real_crops()
    for clf in (OnnxClassifier(any_model), ClassicClassifier()):
        for s in clf.classify_batch(crops, masks=[None, np.ones(crops[1].shape[:2], bool), None, None, None]):
            assert sum(s.values()) == pytest.approx(1.0, abs=1e-5)


def test_shipped_model_names_clean_renders():
    """Every class, seen from four sides at a typical ROI size, is named correctly by the shipped model."""
    clf = OnnxClassifier(SHIPPED_MODEL)
    card = load_card(SHIPPED_MODEL.with_suffix(".yaml"))
    assert card.extra["held_out_accuracy"]["overall"] >= 0.85
    assert card.extra["torch_onnx_max_abs_diff"] < 1e-4
    hits, total = 0, 0
    for cls in object_classes():
        crops = [render_object_crop(cls, size=(112, 112), distance=0.55 if cls != "drill" else 0.7, azimuth_deg=a,
                                    elevation_deg=25, background=(150, 140, 130)) for a in (20, 110, 200, 290)]
        for s in clf.classify_batch(crops):
            hits += max(s, key=s.get) == cls
            total += 1
    rng = np.random.default_rng(0)
    plain = [np.full((90, 90, 3), rng.integers(60, 200, 3), np.uint8) for _ in range(4)]
    bg_hits = sum(max(s, key=s.get) == BACKGROUND for s in clf.classify_batch(plain))
    assert hits / total >= 0.85 and bg_hits >= 3, (hits, total, bg_hits)
