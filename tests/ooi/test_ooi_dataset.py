"""Training data: simulator crops, user photo folders and their errors, the contact sheet."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from hpt4m.errors import ConfigError
from hpt4m.ooi import BACKGROUND
from hpt4m.ooi.training.contact_sheet import contact_sheet
from hpt4m.ooi.training.crops import merge, object_classes, stratified_split
from hpt4m.ooi.training.photos import load_folder
from hpt4m.ooi.training.synthetic import synthetic_crops


def write_photo(path: Path, color, size=(40, 30)) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    img = np.full((size[1], size[0], 3), color, np.uint8)
    cv2.imwrite(str(path), img)


def test_synthetic_crops_cover_every_class_and_repeat_with_the_seed():
    a = synthetic_crops(2, seed=4)
    b = synthetic_crops(2, seed=4)
    assert a.classes == object_classes() + [BACKGROUND]
    assert a.counts() == {c: 2 for c in a.classes}
    for x, y in zip(a.images, b.images):
        assert x.dtype == np.uint8 and x.ndim == 3 and min(x.shape[:2]) >= 40
        assert np.array_equal(x, y)


def test_folder_loads_classes_from_subfolders(tmp_path):
    write_photo(tmp_path / "mug" / "a.jpg", (0, 0, 255))
    write_photo(tmp_path / "mug" / "b.PNG", (0, 0, 250))
    write_photo(tmp_path / "bottle" / "c.png", (0, 255, 0))
    (tmp_path / "bottle" / "notes.txt").write_text("ignored")
    d = load_folder(tmp_path)
    assert d.classes == ["bottle", "mug"] and d.counts() == {"bottle": 1, "mug": 2}
    assert tuple(d.images[0][0, 0]) == (0, 255, 0)  # RGB
    mixed = merge(synthetic_crops(1, seed=0), d)
    assert mixed.classes[-2:] == ["bottle", "mug"] and len(mixed) == 8 + 3


def test_missing_folder(tmp_path):
    with pytest.raises(ConfigError, match="training folder not found"):
        load_folder(tmp_path / "nothing")


def test_folder_without_classes(tmp_path):
    with pytest.raises(ConfigError, match="no class folders"):
        load_folder(tmp_path)


def test_empty_class_folder_is_named(tmp_path):
    write_photo(tmp_path / "mug" / "a.jpg", (0, 0, 255))
    (tmp_path / "drill").mkdir()
    with pytest.raises(ConfigError, match=r"drill: class folder 'drill' has no \.jpg"):
        load_folder(tmp_path)


def test_unreadable_image_is_named(tmp_path):
    write_photo(tmp_path / "mug" / "a.jpg", (0, 0, 255))
    (tmp_path / "mug" / "broken.jpg").write_bytes(b"not a jpeg at all")
    with pytest.raises(ConfigError, match=r"broken\.jpg: not a readable image"):
        load_folder(tmp_path)


def test_stratified_split_keeps_every_class():
    labels = np.repeat(np.arange(4), 10)
    tr, te = stratified_split(labels, 0.2, seed=0)
    assert len(te) == 8 and set(np.bincount(labels[te])) == {2}
    assert not set(tr) & set(te) and len(tr) + len(te) == 40


def test_contact_sheet(tmp_path):
    p = contact_sheet(synthetic_crops(3, seed=2), tmp_path / "sheet.png", per_class=3, tile=40)
    img = cv2.imread(str(p))
    assert img.shape[0] == 8 * 40 and img.shape[1] == 130 + 3 * 40


def test_backdrops_are_used_and_recorded(tmp_path):
    photo = np.zeros((200, 300, 3), np.uint8)
    photo[:, :, 0] = 255  # pure blue in BGR: a colour no procedural backdrop makes
    (tmp_path / "rooms" / "a").mkdir(parents=True)
    cv2.imwrite(str(tmp_path / "rooms" / "a" / "room.png"), photo)
    d = synthetic_crops(4, seed=0, classes=[BACKGROUND], backdrops_dir=tmp_path / "rooms")
    assert d.description["synthetic"]["backdrops"]["photos"] == ["a/room.png"]
    blue = [((im[..., 2] > 150) & (im[..., 0] < 80)).mean() > 0.3 for im in d.images]
    assert any(blue) and not all(blue)  # about half the crops stand in front of the photo


def test_empty_backdrop_folder(tmp_path):
    with pytest.raises(ConfigError, match="no .jpg/.jpeg/.png backdrop photos"):
        synthetic_crops(1, backdrops_dir=tmp_path)
