"""Landmarks to 3D through the registered depth image, robustly.

Each landmark takes the median depth of a small window round its pixel. A window mostly without returns (a hole)
or whose depths spread wide (an edge: part face, part background) gives no point, rather than a wrong one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ...geometry import unproject_pixels
from ...types import Intrinsics


@dataclass
class Lifted:
    """points (N, 3) camera frame, metres (NaN where not lifted); ok (N,) lifted; spread (N,) window depth spread, m."""

    points: NDArray[np.float64]
    ok: NDArray[np.bool_]
    spread: NDArray[np.float64]


def lift_landmarks(uv: NDArray, depth: NDArray, intr: Intrinsics, *, window: int = 5, depth_min: float = 0.2,
                   depth_max: float = 8.0, min_valid: float = 0.6, max_spread: float = 0.03) -> Lifted:
    """(N, 2) pixels -> Lifted. window: odd side in pixels; min_valid: share of the window with a return;
    max_spread: largest 20-80 percentile depth range in the window (edges)."""
    h, w = depth.shape
    r = window // 2
    off = np.arange(-r, r + 1)
    u = np.rint(uv[:, 0]).astype(np.int64)
    v = np.rint(uv[:, 1]).astype(np.int64)
    inside = (u >= 0) & (u < w) & (v >= 0) & (v < h)
    uu = np.clip(u[:, None, None] + off[None, None, :], 0, w - 1)
    vv = np.clip(v[:, None, None] + off[None, :, None], 0, h - 1)
    d = depth[vv, uu].reshape(len(uv), -1).astype(np.float64)
    d[(d < depth_min) | (d > depth_max)] = np.nan
    valid_share = np.isfinite(d).mean(1)
    enough = inside & (valid_share >= min_valid)
    # percentiles of the valid depths per row, vectorised: sort with the holes last, index by each row's count
    ds = np.sort(np.where(np.isfinite(d), d, 1e9), axis=1)
    n = np.isfinite(d).sum(1)
    rows = np.arange(len(uv))
    pick = lambda q: ds[rows, np.clip(np.rint((n - 1) * q).astype(np.int64), 0, d.shape[1] - 1)]  # noqa: E731
    z = np.where(enough, pick(0.5), np.nan)
    spread = np.where(enough, pick(0.8) - pick(0.2), np.inf)
    ok = enough & (spread <= max_spread)
    pts = unproject_pixels(uv, z, intr)
    pts[~ok] = np.nan
    return Lifted(points=pts, ok=ok, spread=spread)
