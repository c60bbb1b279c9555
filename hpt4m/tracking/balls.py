"""Ball circles in a colour mask: Hough circle transform, with contours as the fallback.

Hough finds round blobs even when two touch; every circle is then checked against the mask (it
must be mostly filled) and its centre refined to the sub-pixel centroid of the mask under it.
Blobs the Hough transform missed (a ball cut by the helmet's rim, a small far ball) are taken from
the mask's contours when they are round enough.
"""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray


def _refine(mask: NDArray[np.uint8], u: float, v: float, r: float) -> tuple[float, float, float, float]:
    """Centroid, equivalent radius and fill of the mask within 1.2 r of (u, v)."""
    H, W = mask.shape
    R = 1.2 * r
    u0, u1 = max(0, int(u - R)), min(W, int(u + R) + 2)
    v0, v1 = max(0, int(v - R)), min(H, int(v + R) + 2)
    if u0 >= u1 or v0 >= v1:
        return u, v, r, 0.0
    gu = np.arange(u0, u1, dtype=np.float64)
    gv = np.arange(v0, v1, dtype=np.float64)
    sel = (mask[v0:v1, u0:u1] > 0) & ((gu[None, :] - u) ** 2 + (gv[:, None] - v) ** 2 <= R * R)
    vi, ui = np.nonzero(sel)
    n = len(vi)
    if n == 0:
        return u, v, r, 0.0
    fill = n / max(1.0, np.pi * r * r)
    return float(gu[ui].mean()), float(gv[vi].mean()), float(np.sqrt(n / np.pi)), float(fill)


def find_circles(mask: NDArray[np.uint8], r_min: float, r_max: float, *, min_fill: float = 0.55, hough: bool = True) -> NDArray[np.float64]:
    """(N, 3) balls (u, v, radius) in pixels of a cleaned (H, W) uint8 mask, radius in [r_min, r_max].

    Coordinates are those of `mask` (add the ROI origin for full-image pixels).
    """
    r_min = max(1.0, float(r_min))
    r_max = max(r_min + 1.0, float(r_max))
    found: list[tuple[float, float, float]] = []
    if hough and mask.shape[0] >= 8 and mask.shape[1] >= 8 and mask.any():
        blurred = cv2.GaussianBlur(mask, (5, 5), 1.2)
        circles = cv2.HoughCircles(
            blurred, cv2.HOUGH_GRADIENT, dp=1.0, minDist=1.6 * r_min, param1=120, param2=max(6.0, 0.9 * r_min),
            minRadius=int(np.floor(r_min)), maxRadius=int(np.ceil(r_max)),
        )
        if circles is not None:
            for u, v, r in circles[0]:
                uc, vc, rc, fill = _refine(mask, float(u), float(v), float(r))
                if fill >= min_fill and r_min * 0.8 <= rc <= r_max * 1.2:
                    if all((uc - a) ** 2 + (vc - b) ** 2 > (0.9 * (rc + c)) ** 2 for a, b, c in found):
                        found.append((uc, vc, rc))
    # Contours: the fallback when Hough finds nothing, and for balls it missed.
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    for c in contours:
        area = cv2.contourArea(c)
        if area < np.pi * (0.6 * r_min) ** 2 or area > np.pi * (1.3 * r_max) ** 2:
            continue
        (cu, cv_), cr = cv2.minEnclosingCircle(c)
        if area / (np.pi * cr * cr + 1e-9) < 0.45:
            continue
        m = cv2.moments(c)
        if m["m00"] <= 0:
            continue
        uc, vc = m["m10"] / m["m00"], m["m01"] / m["m00"]
        rc = float(np.sqrt(area / np.pi))
        if all((uc - a) ** 2 + (vc - b) ** 2 > (0.9 * max(rc, c_)) ** 2 for a, b, c_ in found):
            found.append((float(uc), float(vc), rc))
    return np.array(found, dtype=np.float64).reshape(-1, 3)
