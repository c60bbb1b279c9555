"""The thesis's OpenCV classifier on simulator renders whose class is known."""

from __future__ import annotations

import numpy as np
import pytest

from hpt4m.ooi import BACKGROUND, ClassicClassifier
from hpt4m.ooi.training.synthetic import synthetic_crops
from hpt4m.sim.render import render_object_crop


def top(scores: dict) -> str:
    return max(scores, key=scores.get)


@pytest.mark.parametrize("azimuth", [0, 90, 200])
@pytest.mark.parametrize("cls", ["red_ball", "green_bottle"])
def test_clean_renders_are_named(cls, azimuth):
    crop = render_object_crop(cls, size=(96, 112), distance=0.8, azimuth_deg=azimuth, elevation_deg=15)
    s = ClassicClassifier().classify(crop)
    assert top(s) == cls and s[cls] > 0.8
    assert sum(s.values()) == pytest.approx(1.0)


@pytest.mark.parametrize("cls", ["green_cup", "orange_white_cup", "drill", "screwdriver"])
def test_other_objects_are_background(cls):
    """The green cup is green but not long; the others are neither a red disc nor green."""
    crop = render_object_crop(cls, size=(96, 96), distance=0.7, azimuth_deg=30, elevation_deg=20)
    assert top(ClassicClassifier().classify(crop)) == BACKGROUND


def test_plain_and_noise_crops_are_background():
    rng = np.random.default_rng(0)
    clf = ClassicClassifier()
    assert clf.classify(np.full((50, 50, 3), 128, np.uint8))[BACKGROUND] == 1.0
    assert top(clf.classify(rng.integers(0, 256, (64, 64, 3), dtype=np.uint8))) == BACKGROUND


def test_randomised_crops():
    """On ROI-like randomised crops the two known objects are mostly found and background mostly stays."""
    d = synthetic_crops(12, seed=3, classes=["red_ball", "green_bottle", BACKGROUND])
    clf = ClassicClassifier()
    pred = np.array([clf.classes.index(top(clf.classify(im))) for im in d.images])
    truth = np.array([clf.classes.index(d.classes[l]) for l in d.labels])
    for c in clf.classes:
        k = clf.classes.index(c)
        assert (pred[truth == k] == k).mean() >= 0.6, c


def test_red_brown_table_top_is_not_a_ball():
    """A wooden table fills the crop with red-brown: a Hough circle fits it, but it is not round."""
    rng = np.random.default_rng(1)
    crop = np.zeros((120, 160, 3), np.uint8)
    crop[:] = (150, 70, 45)
    crop[:40] = (90, 80, 75)  # the wall behind the table edge
    crop = np.clip(crop + rng.normal(0, 6, crop.shape), 0, 255).astype(np.uint8)
    assert top(ClassicClassifier().classify(crop)) == BACKGROUND
