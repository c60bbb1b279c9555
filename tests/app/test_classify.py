"""`hpt4m classify`: top classes of real photos (and boxes in them), JSON output, and clear errors."""

from __future__ import annotations

import json

import pytest

from hpt4m_app.cli import main
from hpt4m.config import STATIC_DIR

from ..paths import REAL

DESK = REAL / "slambook2_kinect_rgbd" / "ch7_tum_pair" / "1.png"  # TUM fr1 desk: a white mug by the phone
BOTTLES = REAL / "open3d_redwood_rgbd" / "other_formats" / "TUM_color.png"  # lab desk with plastic bottles
MUG_BOX = "436,282,496,360"
GREEN_BOTTLE_BOX = "278,18,318,110"
MODEL = STATIC_DIR / "models" / "ooi.onnx"

needs_real = pytest.mark.skipif(not DESK.is_file() or not BOTTLES.is_file(),
                                reason="shared real samples (../shared/data/real) are absent")
needs_model = pytest.mark.skipif(not MODEL.is_file(), reason="no shipped model")


def classify_json(capsys, *args) -> dict:
    assert main(["classify", *args, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


@needs_real
@needs_model
def test_real_mug_and_bottle_boxes(capsys):
    mug = classify_json(capsys, str(DESK), "--box", MUG_BOX)["results"][0]
    assert mug["box"] == [436, 282, 496, 360] and mug["size"] == [60, 78]
    assert mug["top"][0][0] in ("green_cup", "orange_white_cup"), mug
    bottle = classify_json(capsys, str(BOTTLES), "--box", GREEN_BOTTLE_BOX)["results"][0]
    assert bottle["top"][0][0] == "green_bottle", bottle
    assert len(bottle["top"]) == 3 and bottle["top"][0][1] >= bottle["top"][1][1] >= bottle["top"][2][1]
    assert len(bottle["imagenet"]) == 3 and len(bottle["trained_head"]) == 3


@needs_real
@needs_model
def test_whole_photos_text_output(capsys):
    assert main(["classify", str(DESK), str(BOTTLES), "--top", "2"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 4 and lines[0].startswith(f"{DESK}: ") and lines[2].startswith(f"{BOTTLES}: ")
    assert "ImageNet: desk" in lines[1]  # the backbone's own head sees a desk scene


@needs_real
@needs_model
@pytest.mark.parametrize("box, message", [
    ("1,2,3", "expected four integers"), ("10,10,5,20", "needs 0 <= x0 < x1"),
    ("600,400,700,470", "reaches outside the 640x480 px image"),
])
def test_bad_boxes(capsys, box, message):
    assert main(["classify", str(DESK), "--box", box]) == 2
    assert message in capsys.readouterr().err


@needs_model
def test_unreadable_and_missing_images(capsys, tmp_path):
    bad = tmp_path / "broken.jpg"
    bad.write_bytes(b"\xff\xd8 not really a jpeg")
    assert main(["classify", str(bad)]) == 2
    assert "broken.jpg: not a readable image" in capsys.readouterr().err
    assert main(["classify", str(tmp_path / "nope.png")]) == 2
    assert "nope.png: no such image file" in capsys.readouterr().err


def test_missing_model(capsys, tmp_path):
    img = tmp_path / "grey.png"
    import cv2
    import numpy as np

    cv2.imwrite(str(img), np.full((40, 40, 3), 128, np.uint8))
    assert main(["classify", str(img), "--model", str(tmp_path / "none.onnx")]) == 2
    assert "none.onnx: model file not found" in capsys.readouterr().err
