"""Ball centres from image circles to 3D through the depth image.

A ball seen by a depth camera shows its near cap. Every valid depth pixel p on the ball's disk
gives one estimate of the centre along the ray d through the circle centre: the far root s of
|p - s d| = r (the surface point pushed back by the ball radius, exactly, wherever on the cap it
lies). The median of those estimates over the disk is robust to depth noise, flying pixels at the
rim and a few holes.
"""

from __future__ import annotations

from typing import Optional

import cv2
import numpy as np
from numpy.typing import NDArray

from ..types import Intrinsics

_K3 = np.ones((3, 3), np.uint8)


def lift_ball(
    depth: NDArray[np.float32],
    intr: Intrinsics,
    u: float,
    v: float,
    r_px: float,
    ball_radius: float,
    *,
    mask: Optional[NDArray[np.bool_]] = None,
    inner: float = 0.75,
    min_valid: float = 0.25,
    sphere_fit: bool = True,
    depth_min: float = 0.0,
    depth_max: float = np.inf,
) -> tuple[Optional[NDArray[np.float64]], str]:
    """Centre of a ball seen as the circle (u, v, r_px) in a registered depth image.

    depth: (H, W) float32 metres, 0 = no return. ball_radius: metres. Uses the pixels within
    inner * r_px of the centre; needs at least min_valid of them to have depth. mask: (H, W) bool
    ball-coloured pixels; with it, the pixels used are the ball's own within 1.1 r_px, which keeps a
    partly hidden ball (its circle centre pulled off) from borrowing depth from what hides it, and
    sphere_fit then refines the centre by a robust fit of a sphere of the known radius to them.
    Returns ((3,) centre in the camera frame, metres, "") or (None, reason).
    """
    H, W = depth.shape
    rr = max(1.0, inner * r_px)
    u0, u1 = max(0, int(np.floor(u - rr))), min(W, int(np.ceil(u + rr)) + 1)
    v0, v1 = max(0, int(np.floor(v - rr))), min(H, int(np.ceil(v + rr)) + 1)
    if u0 >= u1 or v0 >= v1:
        return None, "ball outside the depth image"
    patch = depth[v0:v1, u0:u1]
    uu, vv = np.meshgrid(np.arange(u0, u1, dtype=np.float64), np.arange(v0, v1, dtype=np.float64))
    if mask is not None:
        rr = 1.1 * r_px
        u0, u1 = max(0, int(np.floor(u - rr))), min(W, int(np.ceil(u + rr)) + 1)
        v0, v1 = max(0, int(np.floor(v - rr))), min(H, int(np.ceil(v + rr)) + 1)
        patch = depth[v0:v1, u0:u1]
        uu, vv = np.meshgrid(np.arange(u0, u1, dtype=np.float64), np.arange(v0, v1, dtype=np.float64))
        # erode the ball's mask by one pixel: rim pixels mix ball and background depth
        m = mask[v0:v1, u0:u1].astype(np.uint8)
        m = cv2.erode(m, _K3) > 0 if min(m.shape) >= 3 else m > 0
        disk = m & ((uu - u) ** 2 + (vv - v) ** 2 <= rr * rr)
    else:
        disk = (uu - u) ** 2 + (vv - v) ** 2 <= rr * rr
    n_disk = int(disk.sum())
    z = patch[disk].astype(np.float64)
    ok = np.isfinite(z) & (z > max(depth_min, 1e-6)) & (z < depth_max)
    if n_disk == 0 or ok.sum() < max(3, min_valid * n_disk):
        return None, "depth hole on the ball"
    z = z[ok]
    x = (uu[disk][ok] - intr.cx) / intr.fx * z
    y = (vv[disk][ok] - intr.cy) / intr.fy * z
    p = np.stack([x, y, z], axis=1)
    d = np.array([(u - intr.cx) / intr.fx, (v - intr.cy) / intr.fy, 1.0])
    d /= np.linalg.norm(d)
    along = p @ d
    perp2 = (p * p).sum(1) - along**2
    s = along + np.sqrt(np.maximum(ball_radius**2 - perp2, 0.0))
    # Depth far behind the ball (background seen past the rim) pulls the median: keep the near half
    # of the depth spread plus the sphere's own depth.
    s_med = float(np.median(s))
    keep = np.abs(s - s_med) < max(2.0 * ball_radius, 3.0 * float(np.median(np.abs(s - s_med))) + 1e-4)
    if keep.sum() >= 3:
        s_med = float(np.median(s[keep]))
    c = s_med * d
    if sphere_fit and len(p) >= 12:
        c = fit_sphere(p, ball_radius, c)
    return c, ""


def fit_sphere(points: NDArray, radius: float, c0: NDArray, *, iters: int = 6) -> NDArray[np.float64]:
    """Centre of a sphere of known radius through (N, 3) surface points, from the start c0.

    Gauss-Newton on the distances |p - c| - radius with points beyond 2.5 robust sigmas dropped.
    A fit that wanders off (more than a radius from c0) returns c0.
    """
    c = np.asarray(c0, dtype=np.float64).copy()
    keep = np.ones(len(points), dtype=bool)
    for k in range(iters):
        diff = c[None] - points[keep]
        dist = np.linalg.norm(diff, axis=1) + 1e-12
        res = dist - radius
        J = diff / dist[:, None]
        step, *_ = np.linalg.lstsq(J, -res, rcond=None)
        c = c + step
        if k == 1:
            dist_all = np.linalg.norm(c[None] - points, axis=1) - radius
            sig = 1.4826 * np.median(np.abs(dist_all)) + 1e-4
            keep = np.abs(dist_all) <= 2.5 * sig
            if keep.sum() < 8:
                return np.asarray(c0, dtype=np.float64)
        if np.linalg.norm(step) < 1e-5:
            break
    if not np.isfinite(c).all() or np.linalg.norm(c - c0) > radius:
        return np.asarray(c0, dtype=np.float64)
    return c
