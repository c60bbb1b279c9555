"""Training from a user folder mixed with simulator crops, and the errors of the train-ooi verb."""

from __future__ import annotations

import sys

import cv2
import numpy as np
import pytest
import yaml

from hpt4m.errors import ConfigError, DependencyError
from hpt4m.ooi import OnnxClassifier
from hpt4m.ooi.training.train import train_ooi


def test_folder_mixed_with_synthetic(tmp_path):
    rng = np.random.default_rng(0)
    for cls, color in (("blue_box", (200, 40, 30)), ("yellow_duck", (20, 220, 230))):  # BGR on disk
        for i in range(3):
            img = np.full((60, 50, 3), 90, np.uint8)
            cv2.rectangle(img, (10, 10), (40, 50), tuple(int(c) for c in color + rng.integers(-20, 20, 3)), -1)
            (tmp_path / "photos" / cls).mkdir(parents=True, exist_ok=True)
            cv2.imwrite(str(tmp_path / "photos" / cls / f"{i}.png"), img)
    out = tmp_path / "m.onnx"
    card = train_ooi(out=out, data_dir=tmp_path / "photos", synthetic_per_class=1, epochs=2, seed=0,
                     input_size=96, held_out=0.34, photo_views=2, check_crops=2, imagenet_prior=False, log=lambda s: None)
    assert "imagenet_prior" not in card and not OnnxClassifier(out).has_imagenet_prior
    assert card["classes"][-2:] == ["blue_box", "yellow_duck"] and len(card["classes"]) == 10
    assert card["training"]["data"]["folder"]["images"] == {"blue_box": 3, "yellow_duck": 3}
    assert card["training"]["classes_train"]["blue_box"] == 2 * 2  # two photos, two views each
    assert card["training"]["classes_held_out"]["blue_box"] == 1
    saved = yaml.safe_load(out.with_suffix(".yaml").read_text())
    assert saved["classes"] == card["classes"] and saved["input"]["width"] == 96
    clf = OnnxClassifier(out)
    assert len(clf.classify(np.zeros((30, 30, 3), np.uint8))) == 10


def test_no_data_is_a_config_error(tmp_path):
    with pytest.raises(ConfigError, match="no training data"):
        train_ooi(out=tmp_path / "m.onnx", synthetic_per_class=0, log=lambda s: None)


def test_cli_reports_a_bad_folder_in_one_line(tmp_path, capsys):
    from hpt4m_app.cli import main

    (tmp_path / "photos" / "empty_class").mkdir(parents=True)
    assert main(["train-ooi", "--data", str(tmp_path / "photos"), "--out", str(tmp_path / "m.onnx")]) == 2
    err = capsys.readouterr().err
    assert "empty_class" in err and "has no .jpg" in err and "Traceback" not in err
    assert not (tmp_path / "m.onnx").exists()


def test_missing_torch_gives_the_install_hint(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "torch", None)  # what an install without the [train] extra looks like
    with pytest.raises(DependencyError, match=r"pip install -e '\.\[train\]'"):
        train_ooi(out=tmp_path / "m.onnx", synthetic_per_class=1, log=lambda s: None)


def test_scene_crops_and_fine_tuned_blocks(tmp_path):
    out = tmp_path / "m.onnx"
    card = train_ooi(out=out, synthetic_per_class=1, scene_per_class=2, epochs=2, tune_blocks=1, tune_epochs=1, seed=0,
                     input_size=96, held_out=0.34, check_crops=2, log=lambda s: None)
    data = card["training"]["data"]
    assert data["synthetic"]["per_class"] == 1 and data["scene"]["per_class"] == 2 and data["scene"]["scenes"] >= 1
    assert card["backbone"]["tuned_blocks"] == 1 and card["training"]["epochs"] == 1
    assert sum(card["training"]["classes_train"].values()) + sum(card["training"]["classes_held_out"].values()) == 8 * 3
    assert set(card["held_out_accuracy"]["per_source"]) == {"object", "scene"}
    assert card["torch_onnx_max_abs_diff"] <= 1e-4
    clf = OnnxClassifier(out)
    scores = clf.classify(np.zeros((30, 30, 3), np.uint8))
    assert len(scores) == 8 and abs(sum(scores.values()) - 1.0) < 1e-4
    # the ImageNet prior is grafted on by default, on the pretrained (not the fine-tuned) last block
    assert clf.has_imagenet_prior and card["imagenet_prior"]["class_map"]["drill"] == ["power drill"]
    assert card["imagenet_prior"]["held_out_accuracy"]["n"] == sum(card["training"]["classes_held_out"].values())


@pytest.mark.parametrize("args, match", [
    (["--scene-per-class", "-1"], "--scene-per-class must be >= 0"),
    (["--tune-blocks", "9"], "tune_blocks"),
])
def test_cli_rejects_bad_scene_and_tuning_options(tmp_path, capsys, args, match):
    from hpt4m_app.cli import main

    assert main(["train-ooi", "--synthetic", "1", "--out", str(tmp_path / "m.onnx"), "--debug-dir", "", *args]) == 2
    err = capsys.readouterr().err
    assert match in err and "Traceback" not in err
    assert not (tmp_path / "m.onnx").exists()
