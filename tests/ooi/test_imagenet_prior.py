"""The ImageNet prior: the blend's arithmetic, the grafted graph against it, and the card's class map."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from hpt4m.ooi import OnnxClassifier
from hpt4m.ooi.imagenet_prior import IMAGENET_MAP, blend, imagenet_names, map_matrix
from hpt4m.sim.render import render_object_crop
from tests.helpers import SHIPPED_MODEL

CLASSES = ["green_cup", "orange_white_cup", "drill", "background"]


def one_hot(k: int) -> np.ndarray:
    q = np.zeros((1, 1000))
    q[0, k] = 1.0
    return q


def test_blend_follows_imagenet_where_it_names_a_mapped_class():
    m = map_matrix(CLASSES, IMAGENET_MAP)
    p = np.array([[0.1, 0.1, 0.2, 0.6]])  # the trained head thinks: background
    drill = blend(p, one_hot(740), m)  # ImageNet: certainly a power drill
    assert drill.sum() == pytest.approx(1.0) and drill[0].argmax() == CLASSES.index("drill")
    assert drill[0, 2] == pytest.approx(1.0, abs=1e-4)
    mug = blend(np.array([[0.3, 0.1, 0.0, 0.6]]), one_hot(504), m)  # "coffee mug": split by the trained head
    assert mug[0, :2] == pytest.approx([0.75, 0.25], abs=1e-4) and mug[0, 3] == pytest.approx(0.0, abs=1e-6)
    desk = blend(p, one_hot(526), m)  # "desk" maps to none of ours: the trained head stands
    np.testing.assert_allclose(desk, p)
    half = blend(p, 0.5 * one_hot(740) + 0.5 * one_hot(526), m, weight=0.5)
    assert half.sum() == pytest.approx(1.0) and half[0, 2] == pytest.approx(0.75 * 0.2 + 0.25)


def test_names_and_map_agree():
    names = imagenet_names()
    assert len(names) == 1000
    for cls, pairs in IMAGENET_MAP.items():
        for k, name in pairs:
            assert names[k] == name, (cls, k)


def test_shipped_graph_blends_as_the_card_says():
    clf = OnnxClassifier(SHIPPED_MODEL)
    assert clf.has_imagenet_prior
    card = yaml.safe_load(SHIPPED_MODEL.with_suffix(".yaml").read_text())
    prior = card["imagenet_prior"]
    assert prior["class_map"]["drill"] == ["power drill"] and "coffee mug" in prior["class_map"]["green_cup"]
    crops = [render_object_crop(c, size=(120, 120), azimuth_deg=30.0, elevation_deg=25.0) for c in ("drill", "green_cup", "paddle")]
    out = clf.explain(crops)
    m = map_matrix(clf.classes, IMAGENET_MAP)
    np.testing.assert_allclose(out["scores"], blend(out["trained"], out["imagenet"], m, prior["weight"]), atol=1e-5)
    np.testing.assert_allclose(out["scores"].sum(axis=1), 1.0, atol=1e-5)
    # the classifier interface hands out the blend
    np.testing.assert_allclose([list(d.values()) for d in clf.classify_batch(crops)], out["scores"], atol=1e-6)
