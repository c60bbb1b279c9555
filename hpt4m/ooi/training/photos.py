"""User photos for training: a folder `DIR/CLASS/*.jpg|png` of labelled photos (the way the thesis retrained its
model on its lab objects), and backdrop photos to render objects over."""

from __future__ import annotations

from pathlib import Path
from typing import Union

import cv2
import numpy as np
from numpy.typing import NDArray

from ...errors import ConfigError
from ..classify import MIN_CROP_PX
from .crops import LabelledCrops


IMAGE_SUFFIXES = (".jpg", ".jpeg", ".png")
MAX_PHOTO_PX = 320  # user photos are shrunk to this longer side on load (memory; the net sees 224 px)


def read_image(path: Union[str, Path], *, max_px: int = MAX_PHOTO_PX) -> NDArray[np.uint8]:
    """(h, w, 3) uint8 RGB of an image file; ConfigError names the file when it cannot be read."""
    path = Path(path)
    try:
        data = np.fromfile(str(path), dtype=np.uint8)
    except OSError as e:
        raise ConfigError(f"{path}: cannot read image file: {e.strerror}") from None
    bgr = cv2.imdecode(data, cv2.IMREAD_COLOR) if data.size else None
    if bgr is None:
        raise ConfigError(f"{path}: not a readable image (corrupt or not JPEG/PNG); fix or remove it")
    if min(bgr.shape[:2]) < MIN_CROP_PX:
        raise ConfigError(f"{path}: image is {bgr.shape[1]}x{bgr.shape[0]} px, too small (need {MIN_CROP_PX} px a side)")
    s = max_px / max(bgr.shape[:2])
    if s < 1.0:
        bgr = cv2.resize(bgr, (round(bgr.shape[1] * s), round(bgr.shape[0] * s)), interpolation=cv2.INTER_AREA)
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def load_folder(root: Union[str, Path]) -> LabelledCrops:
    """Photos from `root/CLASS/*.jpg|jpeg|png`; the sub-folder names are the classes (sorted).

    Raises ConfigError naming the folder or file: a missing root, no class folders, a class folder
    with no images, an unreadable image.
    """
    root = Path(root)
    if not root.is_dir():
        raise ConfigError(f"{root}: training folder not found; expected {root}/CLASS/*.jpg|png")
    class_dirs = sorted(d for d in root.iterdir() if d.is_dir() and not d.name.startswith("."))
    if not class_dirs:
        raise ConfigError(f"{root}: no class folders; expected {root}/CLASS/*.jpg|png, one folder per class")
    images, labels, classes = [], [], []
    for d in class_dirs:
        files = sorted(f for f in d.iterdir() if f.is_file() and f.suffix.lower() in IMAGE_SUFFIXES)
        if not files:
            raise ConfigError(f"{d}: class folder {d.name!r} has no .jpg/.jpeg/.png images; add some or remove the folder")
        classes.append(d.name)
        for f in files:
            images.append(read_image(f))
            labels.append(len(classes) - 1)
    desc = {"folder": {"path": str(root), "images": {c: int(sum(1 for l in labels if l == i)) for i, c in enumerate(classes)}}}
    return LabelledCrops(images, np.array(labels, np.int64), classes, desc)


def load_backdrops(root: Union[str, Path]) -> tuple[list[NDArray[np.uint8]], list[str]]:
    """Every .jpg/.jpeg/.png under `root` (recursively, following links) and their paths (relative, or a link's target).

    ConfigError when there is none or one is unreadable."""
    root = Path(root)
    if not root.is_dir():
        raise ConfigError(f"{root}: backdrop folder not found")
    files = sorted(f for f in root.rglob("*") if f.is_file() and f.suffix.lower() in IMAGE_SUFFIXES)
    if not files:
        raise ConfigError(f"{root}: no .jpg/.jpeg/.png backdrop photos in it")
    names = [str(f.resolve()) if f.is_symlink() else str(f.relative_to(root)) for f in files]  # where a link's photo really is
    return [read_image(f, max_px=640) for f in files], names
