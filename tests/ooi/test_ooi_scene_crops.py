"""Scene crops: ROI-like crops cut from simulator images of random table-top clutter."""

from __future__ import annotations

import numpy as np
import pytest

from hpt4m.errors import ConfigError
from hpt4m.ooi import BACKGROUND
from hpt4m.ooi.classify import MASK_GREY, MIN_CROP_PX
from hpt4m.ooi.training.clutter import place_on_table, random_table, random_table_scene, render_scene_image
from hpt4m.ooi.training.crops import object_classes
from hpt4m.ooi.training.scene_crops import SCENE_MIN_KEPT, background_crop, grey_outside_object, object_crops, scene_crops


def test_scene_crops_cover_every_class_and_repeat_with_the_seed():
    a = scene_crops(2, seed=5)
    b = scene_crops(2, seed=5)
    assert a.classes == object_classes() + [BACKGROUND]
    assert a.counts() == {c: 2 for c in a.classes}
    assert a.description["scene"]["per_class"] == 2 and a.description["scene"]["seed"] == 5
    assert a.description["scene"]["scenes"] >= 1
    for x, y in zip(a.images, b.images):
        assert x.dtype == np.uint8 and x.ndim == 3 and x.shape[2] == 3 and min(x.shape[:2]) >= MIN_CROP_PX
        assert np.array_equal(x, y)
    c = scene_crops(2, seed=6)
    assert any(x.shape != y.shape or not np.array_equal(x, y) for x, y in zip(a.images, c.images))


def test_a_subset_of_classes():
    d = scene_crops(1, seed=0, classes=["drill", "screwdriver"])
    assert d.classes == ["drill", "screwdriver", BACKGROUND] and d.counts() == {c: 1 for c in d.classes}


@pytest.mark.parametrize("kwargs, match", [
    ({"n_per_class": -1}, "integer >= 0"),
    ({"n_per_class": 1.5}, "integer >= 0"),
    ({"n_per_class": 1, "classes": ["unicorn"]}, "unicorn"),
    ({"n_per_class": 1, "classes": []}, "simulator object classes"),
])
def test_bad_arguments_are_config_errors(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        scene_crops(**kwargs)


def test_objects_are_spaced_on_the_table_top():
    rng = np.random.default_rng(3)
    for _ in range(20):
        table = random_table(rng, [9.0, 9.0, 3.0])
        spots = np.array(place_on_table(rng, table, ["drill"] * 6))
        assert len(spots) >= 2
        d = np.linalg.norm(spots[:, None] - spots[None], axis=2)
        np.fill_diagonal(d, np.inf)
        assert d.min() >= 0.12 - 1e-9
        assert (d.min(axis=1) <= 0.35 + 1e-9).all()  # each one next to another: clutter
        # inside the top: within the table's half extent in its own frame
        a = np.radians(table.yaw_deg)
        local = (spots - np.array(table.position[:2])) @ np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
        assert (np.abs(local) <= np.array(table.size[:2]) / 2).all()


def _rendered(seed: int):
    rng = np.random.default_rng(seed)
    scene = random_table_scene(rng, object_classes())
    color, owner = render_scene_image(scene, rng)
    return scene, color, owner, rng


def test_object_crops_show_their_object_and_often_a_neighbour():
    with_neighbour = total = 0
    for seed in range(6):
        scene, color, owner, rng = _rendered(seed)
        assert color.shape == (480, 640, 3) and color.dtype == np.uint8 and owner.shape == (480, 640)
        for sc in object_crops(color, owner, scene, rng, mask_share=0.0):
            u0, v0, u1, v1 = sc.box
            box_owner = owner[v0:v1, u0:u1]
            assert sc.cls == scene.objects[sc.index].cls and sc.image.shape == (v1 - v0, u1 - u0, 3)
            assert (box_owner == sc.index).sum() >= SCENE_MIN_KEPT * (owner == sc.index).sum()
            total += 1
            with_neighbour += bool(((box_owner >= 0) & (box_owner != sc.index)).any())
    assert total >= 6
    assert with_neighbour >= 2  # clutter: other objects intrude into the box


def test_background_crops_hold_no_object_centre():
    found = 0
    for seed in range(4):
        scene, color, owner, rng = _rendered(seed)
        bg = background_crop(color, owner, rng)
        if bg is None:
            continue
        found += 1
        u0, v0, u1, v1 = bg.box
        assert bg.cls == BACKGROUND and bg.image.shape == (v1 - v0, u1 - u0, 3)
        assert (owner[v0:v1, u0:u1] >= 0).mean() <= 0.1
        for i in np.unique(owner[owner >= 0]):
            cv, cu = np.argwhere(owner == i).mean(0)
            assert not (v0 <= cv < v1 and u0 <= cu < u1)
    assert found >= 2


def test_grey_outside_the_dilated_object():
    crop = np.full((40, 40, 3), 200, np.uint8)
    obj = np.zeros((40, 40), bool)
    obj[15:25, 15:25] = True
    out = grey_outside_object(crop, obj, np.random.default_rng(0))
    assert (out[obj] == 200).all()  # the object itself is kept
    assert (out[0, 0] == MASK_GREY).all() and (out == MASK_GREY).all(axis=2).sum() > 0
