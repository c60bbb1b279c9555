"""The classifier interface (crop in, class scores out), crop checks, and the factory.

Every classifier names what an ROI crop shows: `classify(crop_rgb)` returns a score per class
(non-negative, summing to 1) and `classify_batch(crops)` does the same for several crops at
once, as the slice search sends the crops of all its threshold levels together.
"""

from __future__ import annotations

from pathlib import Path
from typing import Optional, Sequence

import numpy as np
from numpy.typing import NDArray

from ..errors import HPT4MError

BACKGROUND = "background"  # the class of a crop that shows no object of interest
MIN_CROP_PX = 4  # a crop's shorter side must have at least this many pixels
MASK_GREY = 128  # value that masked-out (non-ROI) pixels are set to


class CropError(HPT4MError, ValueError):
    """A crop handed to a classifier is empty, too small, or not (H, W, 3) uint8 RGB."""


class Classifier:
    """Names what an RGB crop shows.

    Subclasses set `classes` and implement `_scores(crops) -> (N, C) float` on checked
    (H, W, 3) uint8 crops (already masked); this base class does the checks and the dicts.
    """

    classes: list[str]
    name: str = "classifier"

    def classify(self, crop_rgb: NDArray[np.uint8], mask: Optional[NDArray[np.bool_]] = None) -> dict[str, float]:
        """Class scores of one crop.

        crop_rgb: (H, W, 3) uint8 RGB, H and W >= MIN_CROP_PX.
        mask: optional (H, W) bool, True on ROI pixels; the others are greyed out first.
        Returns {class: score}, scores in [0, 1] summing to 1, in `classes` order.
        """
        return self.classify_batch([crop_rgb], None if mask is None else [mask])[0]

    def classify_batch(
        self, crops: Sequence[NDArray[np.uint8]], masks: Optional[Sequence[Optional[NDArray[np.bool_]]]] = None
    ) -> list[dict[str, float]]:
        """Class scores of several crops (of any sizes) in one call; see `classify`."""
        if masks is not None and len(masks) != len(crops):
            raise CropError(f"got {len(crops)} crops but {len(masks)} masks; pass one mask (or None) per crop")
        if len(crops) == 0:
            return []
        checked = [
            apply_mask(check_crop(c, where=f"crop {i}"), None if masks is None else masks[i], where=f"mask {i}")
            for i, c in enumerate(crops)
        ]
        scores = np.asarray(self._scores(checked), dtype=np.float64)
        assert scores.shape == (len(checked), len(self.classes)), scores.shape
        return [dict(zip(self.classes, map(float, row))) for row in scores]

    def _scores(self, crops: list[NDArray[np.uint8]]) -> NDArray[np.float64]:  # pragma: no cover - abstract
        raise NotImplementedError


def check_crop(crop: object, *, where: str = "crop") -> NDArray[np.uint8]:
    """Return `crop` as a contiguous (H, W, 3) uint8 array or raise CropError saying what came."""
    arr = np.asarray(crop)
    if arr.ndim != 3 or arr.shape[2] != 3 or arr.dtype != np.uint8:
        raise CropError(f"{where}: expected an (H, W, 3) uint8 RGB image, got shape {arr.shape} dtype {arr.dtype}")
    h, w = arr.shape[:2]
    if min(h, w) < MIN_CROP_PX:
        raise CropError(
            f"{where}: {w}x{h} px is too small to classify (need at least {MIN_CROP_PX}x{MIN_CROP_PX}); "
            "skip empty or degenerate ROIs before classifying"
        )
    return np.ascontiguousarray(arr)


def apply_mask(crop: NDArray[np.uint8], mask: Optional[NDArray[np.bool_]], *, where: str = "mask") -> NDArray[np.uint8]:
    """Grey out (MASK_GREY) the pixels of `crop` where the (H, W) bool `mask` is False."""
    if mask is None:
        return crop
    m = np.asarray(mask)
    if m.shape != crop.shape[:2]:
        raise CropError(f"{where}: expected an (H, W) = {crop.shape[:2]} bool mask matching its crop, got shape {m.shape}")
    out = crop.copy()
    out[~m.astype(bool)] = MASK_GREY
    return out


def resolve_model_path(path: str) -> Path:
    """A model path from the config: absolute; `static/...`, a shipped model (package data, wherever hpt4m is
    installed); else relative to the working folder."""
    from ..resources import STATIC_DIR

    p = Path(path).expanduser()
    if p.is_absolute():
        return p
    if p.parts and p.parts[0] == "static":
        return STATIC_DIR.joinpath(*p.parts[1:])
    return Path.cwd() / p


def make_classifier(cfg) -> Classifier:
    """The classifier the OOIConfig section `cfg` selects (`cfg.classifier`: classic | onnx)."""
    if cfg.classifier == "classic":
        from .classic import ClassicClassifier

        return ClassicClassifier.from_config(cfg)
    if cfg.classifier == "onnx":
        from .onnx_model import OnnxClassifier

        return OnnxClassifier.from_config(cfg)
    from ..errors import ConfigError

    raise ConfigError(f"ooi.classifier: {cfg.classifier!r} is not one of classic, onnx")
