"""The thesis's OpenCV classifier: red balls by colour and Hough roundness, green bottles by colour and shape.

A red ball is a red blob that is round: its contour's circularity and a Hough circle that fits it.
A green bottle is a green blob whose bounding box is long: the ratio of the long side to the short
side of its minimum-area rectangle (the thesis used the upright box's height/width; the rotated box
also accepts a tilted bottle). Anything else scores as background. Fast (no model), two classes.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from .classify import BACKGROUND, Classifier

WORK_PX = 80  # crops are shrunk so the longer side is at most this many pixels (speed; shapes survive)

# OpenCV HSV: H 0..180, S and V 0..255.
RED_LO1, RED_HI1 = (0, 90, 50), (10, 255, 255)
RED_LO2, RED_HI2 = (170, 90, 50), (180, 255, 255)
GREEN_LO, GREEN_HI = (35, 60, 40), (90, 255, 255)


@dataclass
class BlobShape:
    """The largest blob of one colour in a crop."""

    fraction: float  # blob area / crop area
    circularity: float  # 4 pi A / P^2: 1 for a disc
    elongation: float  # long / short side of the minimum-area rectangle (>= 1)
    solidity: float  # blob area / rectangle area
    hough_round: bool  # a Hough circle of about the blob's size sits on it


def color_masks(crop_rgb: NDArray[np.uint8]) -> tuple[NDArray[np.uint8], NDArray[np.uint8]]:
    """(red, green) uint8 masks (0/255) of a (H, W, 3) uint8 RGB crop."""
    hsv = cv2.cvtColor(crop_rgb, cv2.COLOR_RGB2HSV)
    red = cv2.inRange(hsv, RED_LO1, RED_HI1) | cv2.inRange(hsv, RED_LO2, RED_HI2)
    green = cv2.inRange(hsv, GREEN_LO, GREEN_HI)
    k = np.ones((3, 3), np.uint8)
    return cv2.morphologyEx(red, cv2.MORPH_OPEN, k), cv2.morphologyEx(green, cv2.MORPH_OPEN, k)


def largest_blob(mask: NDArray[np.uint8], *, hough: bool) -> BlobShape | None:
    """Shape measures of the largest 8-connected blob of a 0/255 mask; None when there is none."""
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    if not contours:
        return None
    c = max(contours, key=cv2.contourArea)
    area = float(cv2.contourArea(c))
    if area < 4.0:
        return None
    perim = float(cv2.arcLength(c, True))
    (_, _), (rw, rh), _ = cv2.minAreaRect(c)
    short, long_ = sorted((max(rw, 1.0), max(rh, 1.0)))
    round_ok = False
    if hough:
        r_blob = np.sqrt(area / np.pi)
        x, y, w, h = cv2.boundingRect(c)
        blurred = cv2.GaussianBlur(mask, (5, 5), 1.5)
        circles = cv2.HoughCircles(
            blurred, cv2.HOUGH_GRADIENT, dp=1.0, minDist=max(mask.shape), param1=100, param2=10,
            minRadius=max(2, int(0.6 * r_blob)), maxRadius=max(3, int(1.5 * r_blob) + 1),
        )
        if circles is not None:
            cx, cy, r = circles[0, 0]
            inside = x <= cx <= x + w and y <= cy <= y + h
            round_ok = bool(inside and abs(r - r_blob) <= 0.35 * r_blob + 1.0)
    return BlobShape(
        fraction=area / float(mask.shape[0] * mask.shape[1]),
        circularity=float(min(1.0, 4.0 * np.pi * area / max(perim * perim, 1e-9))),
        elongation=long_ / short,
        solidity=float(min(1.0, area / (short * long_))),
        hough_round=round_ok,
    )


def _ramp(x: float, lo: float, hi: float) -> float:
    return float(np.clip((x - lo) / (hi - lo), 0.0, 1.0))


class ClassicClassifier(Classifier):
    """Colour-and-shape classifier of red_ball, green_bottle and background (no model file)."""

    name = "classic"

    def __init__(self, *, min_fraction: float = 0.03, bottle_aspect: float = 1.8) -> None:
        """min_fraction: smallest blob, as a fraction of the crop area, that counts as an object.
        bottle_aspect: long/short ratio at and above which a green blob fully scores as a bottle."""
        self.classes = ["red_ball", "green_bottle", BACKGROUND]
        self.min_fraction = float(min_fraction)
        self.bottle_aspect = float(bottle_aspect)

    @classmethod
    def from_config(cls, cfg) -> "ClassicClassifier":
        return cls(
            min_fraction=getattr(cfg, "classic_min_fraction", 0.03),
            bottle_aspect=getattr(cfg, "classic_bottle_aspect", 1.8),
        )

    def _scores(self, crops: list[NDArray[np.uint8]]) -> NDArray[np.float64]:
        return np.array([self._one(c) for c in crops])

    def _one(self, crop: NDArray[np.uint8]) -> list[float]:
        h, w = crop.shape[:2]
        s = WORK_PX / max(h, w)
        if s < 1.0:
            crop = cv2.resize(crop, (max(1, round(w * s)), max(1, round(h * s))), interpolation=cv2.INTER_AREA)
        red, green = color_masks(crop)
        ball = bottle = 0.0
        rb = largest_blob(red, hough=True)
        if rb is not None:
            size = _ramp(rb.fraction, 0.5 * self.min_fraction, self.min_fraction)
            # both cues must agree: a Hough circle also "fits" a red-brown wooden table top
            roundness = _ramp(rb.circularity, 0.55, 0.8) * (0.6 + 0.4 * float(rb.hough_round))
            compact = 1.0 - _ramp(rb.elongation, 1.4, 2.0)
            ball = size * roundness * compact
        gb = largest_blob(green, hough=False)
        if gb is not None:
            size = _ramp(gb.fraction, 0.5 * self.min_fraction, self.min_fraction)
            long_ = _ramp(gb.elongation, 1.25, self.bottle_aspect)
            bottle = size * long_ * _ramp(gb.solidity, 0.35, 0.6)
        bg = 1.0 - max(ball, bottle)
        total = ball + bottle + bg
        return [ball / total, bottle / total, bg / total]
