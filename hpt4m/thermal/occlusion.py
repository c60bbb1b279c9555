"""Line of sight from the head: which envelope points the subject can actually see.

`visible_from` samples each head-to-point segment and projects the samples into the depth image: a
sample behind (or on) the measured surface lies in occupied or never-observed space, which blocks the
view. This removes the point-cloud "x-ray" heat of thesis 5.2 (Figure 39). `nearest_blob` is the
thesis's own heuristic, kept for comparison.
"""

from __future__ import annotations

from typing import Callable, Optional

import numpy as np
from numpy.typing import NDArray

from ..types import Intrinsics
from .voxels import label_voxels


def visible_from(
    origin: NDArray,
    targets: NDArray,
    depth: NDArray,
    intr: Intrinsics,
    *,
    stride: int = 1,
    step: float = 0.03,
    margin: float = 0.15,
    head_margin: float = 0.3,
    tolerance: float = 0.03,
    occupied: Optional[Callable[[NDArray], NDArray]] = None,
) -> NDArray[np.bool_]:
    """(N,) True where the segment from `origin` (3,) to each target (N, 3) crosses only observed free space.

    All in the camera frame. depth: the depth image subsampled by `stride` ((H/stride, W/stride) float32
    metres; 0 = never observed, +inf = known free, e.g. the subject's own body). Samples every `step`
    metres start `head_margin` from the head and stop `margin` before the target. A sample blocks when it
    is outside the image or behind the camera, on a never-observed pixel, within `tolerance` of the
    measured depth or behind it, or -- with `occupied` ((K, 3) camera-frame samples -> (K,) bool, the
    map's occupancy) -- inside an occupied voxel: that catches thin surfaces the camera sees from both
    sides, like a table top with the floor visible below it.
    """
    tg = np.asarray(targets, dtype=np.float32).reshape(-1, 3)
    n = len(tg)
    if n == 0:
        return np.zeros(0, dtype=bool)
    o = np.asarray(origin, dtype=np.float32).reshape(3)
    vec = tg - o
    length = np.linalg.norm(vec, axis=1)
    span = np.maximum(length - margin - head_margin, 0)
    count = np.where(span > 0, np.ceil(span / step).astype(np.intp) + 1, 0)  # ragged: samples per segment
    total = int(count.sum())
    if total == 0:
        return np.ones(n, dtype=bool)
    seg = np.repeat(np.arange(n), count)
    first = np.cumsum(count) - count
    k = np.arange(total) - first[seg]
    s = np.minimum(head_margin + k * np.float32(step), head_margin + span[seg]).astype(np.float32)
    unit = vec / np.maximum(length, 1e-9)[:, None]
    P = o[None, :] + unit[seg] * s[:, None]  # (total, 3)
    z = P[:, 2]
    hs, ws = depth.shape
    zs = np.maximum(z, np.float32(1e-3))
    u = np.rint((P[:, 0] / zs * intr.fx + intr.cx) / stride)
    v = np.rint((P[:, 1] / zs * intr.fy + intr.cy) / stride)
    inimg = (z > 1e-3) & (u >= 0) & (u < ws) & (v >= 0) & (v < hs)
    ui = np.where(inimg, u, 0).astype(np.intp)
    vi = np.where(inimg, v, 0).astype(np.intp)
    d = depth[vi, ui]
    blocked = ~inimg | (d <= 0) | (z > d - tolerance)
    if occupied is not None:
        free = np.flatnonzero(~blocked)
        if len(free):
            blocked[free] = occupied(P[free])
    hit = np.zeros(n, dtype=bool)
    hit[seg[blocked]] = True
    return ~hit


def nearest_blob(coords: NDArray, distances: NDArray) -> NDArray[np.bool_]:
    """The thesis heuristic: of the 26-connected voxel blobs (coords (N, 3) int), keep the one nearest the head.

    distances: (N,) distance of each voxel from the head. Returns (N,) keep mask.
    """
    n = len(coords)
    if n == 0:
        return np.zeros(0, dtype=bool)
    labels = label_voxels(coords)
    best = np.full(labels.max() + 1, np.inf)
    np.minimum.at(best, labels, distances)
    return labels == int(np.argmin(best))
