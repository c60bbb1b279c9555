"""Colour masks in HSV, their clean-up, and the orange helmet blob that gives the ROI.

HSV is OpenCV's: hue 0..180, saturation and value 0..255. A range whose lowest hue is above its
highest wraps round red (e.g. [170 .. 10]).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import cv2
import numpy as np
from numpy.typing import NDArray

from ..types import Intrinsics

_K3 = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (3, 3))


def hsv_mask(hsv: NDArray[np.uint8], lo: Sequence[float], hi: Sequence[float]) -> NDArray[np.uint8]:
    """(H, W) uint8 mask (255 inside) of an (H, W, 3) HSV image within [lo, hi]; hue may wrap."""
    lo = np.clip(np.asarray(lo, dtype=np.float64), 0, 255)
    hi = np.clip(np.asarray(hi, dtype=np.float64), 0, 255)
    if lo[0] <= hi[0]:
        return cv2.inRange(hsv, lo, hi)
    a = cv2.inRange(hsv, lo, np.array([180.0, hi[1], hi[2]]))
    b = cv2.inRange(hsv, np.array([0.0, lo[1], lo[2]]), hi)
    return cv2.bitwise_or(a, b)


def clean_mask(mask: NDArray[np.uint8], *, erode: int = 1, dilate: int = 1, blur: int = 0) -> NDArray[np.uint8]:
    """Erode then dilate (drop colour specks), optionally Gaussian-blur and re-threshold (round the blobs)."""
    if erode:
        mask = cv2.erode(mask, _K3, iterations=erode)
    if dilate:
        mask = cv2.dilate(mask, _K3, iterations=dilate)
    if blur:
        k = 2 * blur + 1
        mask = cv2.GaussianBlur(mask, (k, k), 0)
        _, mask = cv2.threshold(mask, 127, 255, cv2.THRESH_BINARY)
    return mask


@dataclass
class HelmetBlob:
    """One orange blob that could be the helmet."""

    box: tuple[int, int, int, int]  # (u0, v0, u1, v1) full-resolution pixels, u1/v1 exclusive
    area_px: float  # full-resolution pixels
    depth: float  # median depth of the blob, metres (0 when unknown)
    size_m: float  # larger side of the blob's box at that depth, metres


def find_helmet_blobs(
    color: NDArray[np.uint8],
    depth: NDArray[np.float32],
    intr: Intrinsics,
    *,
    lo: Sequence[float],
    hi: Sequence[float],
    downscale: int = 4,
    size_min: float = 0.12,
    size_max: float = 0.55,
    max_blobs: int = 3,
) -> tuple[list[HelmetBlob], str]:
    """Orange blobs of plausible metric size, largest first, found on a downscaled image.

    color: (H, W, 3) uint8 RGB; depth: (H, W) float32 metres. Returns (blobs, reason when none).
    """
    s = max(1, int(downscale))
    H, W = depth.shape
    # plain subsampling: the helmet is large, and this costs nothing next to a resize
    small = np.ascontiguousarray(color[s // 2 :: s, s // 2 :: s]) if s > 1 else color
    hsv = cv2.cvtColor(small, cv2.COLOR_RGB2HSV)
    mask = clean_mask(hsv_mask(hsv, lo, hi), erode=1, dilate=2)
    n, lab, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    if n <= 1:
        return [], "no helmet in view"
    order = np.argsort(-stats[1:, cv2.CC_STAT_AREA]) + 1
    sy, sx = H / small.shape[0], W / small.shape[1]
    dsmall = depth[s // 2 :: s, s // 2 :: s] if s > 1 else depth
    blobs: list[HelmetBlob] = []
    why = "no helmet in view"
    f = 0.5 * (intr.fx + intr.fy)
    for i in order[: 4 * max_blobs]:
        x, y, w, h, area = stats[i]
        if area < 4:
            break
        sel = lab[y : y + h, x : x + w] == i
        dz = dsmall[y : y + h, x : x + w][sel]
        dz = dz[np.isfinite(dz) & (dz > 0)]
        if len(dz) < 3:
            why = "orange blob without depth"
            continue
        z = float(np.median(dz))
        size_m = max(w * sx, h * sy) * z / f
        if not size_min <= size_m <= size_max:
            why = f"orange blob of implausible size ({size_m:.2f} m)"
            continue
        box = (int(x * sx), int(y * sy), int(min(W, (x + w) * sx)), int(min(H, (y + h) * sy)))
        blobs.append(HelmetBlob(box=box, area_px=float(area * sx * sy), depth=z, size_m=size_m))
        if len(blobs) >= max_blobs:
            break
    return blobs, ("" if blobs else why)


def pad_box(box: tuple[int, int, int, int], pad_px: float, shape: tuple[int, int]) -> tuple[int, int, int, int]:
    """Grow (u0, v0, u1, v1) by pad_px on every side, clipped to an (H, W) image."""
    H, W = shape
    p = int(np.ceil(pad_px))
    return max(0, box[0] - p), max(0, box[1] - p), min(W, box[2] + p), min(H, box[3] + p)
