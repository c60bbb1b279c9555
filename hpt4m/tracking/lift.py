"""Ball centres from image circles to 3D through the depth image.

A ball seen by a depth camera shows its near cap. Every valid depth pixel p on the ball gives one
estimate of the centre along the ray d through the circle centre: the far root s of
|p - s d| = r (the surface point pushed back by the ball radius, exactly, wherever on the cap it
lies). The median of those estimates over the ball's disk is robust to depth noise, flying pixels
at the rim and a few holes. When the ball's colour mask is given, only the ball's own pixels are
used and a sphere of the known radius is then fitted to them, which also corrects the circle centre
of a ball that something hides in part.
"""

from __future__ import annotations

from typing import Optional

import cv2
import numpy as np
from numpy.typing import NDArray

from ..geometry import unproject_pixels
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
    mask: Optional[NDArray[np.uint8]] = None,
    mask_origin: tuple[int, int] = (0, 0),
    inner: float = 0.75,
    min_valid: float = 0.25,
    sphere_fit: bool = True,
) -> tuple[Optional[NDArray[np.float64]], str]:
    """Centre of a ball seen as the circle (u, v, r_px) in a registered depth image.

    depth: (H, W) float32 metres, 0 = no return; ball_radius: metres. Without `mask` the pixels
    within inner * r_px of the centre are used. mask: (h, w) uint8 ball-colour mask (non-zero =
    ball) whose pixel [0, 0] is image pixel mask_origin = (u0, v0); then the ball's own pixels
    within 1.1 r_px are used (eroded by one pixel: rim pixels mix ball and background depth).
    At least min_valid of the pixels must have depth.
    Returns ((3,) centre in the camera frame, metres, "") or (None, reason).
    """
    H, W = depth.shape
    rr = 1.1 * r_px if mask is not None else max(1.0, inner * r_px)
    u0, u1 = max(0, int(np.floor(u - rr))), min(W, int(np.ceil(u + rr)) + 1)
    v0, v1 = max(0, int(np.floor(v - rr))), min(H, int(np.ceil(v + rr)) + 1)
    if mask is not None:
        mu, mv = mask_origin
        u0, u1 = max(u0, mu), min(u1, mu + mask.shape[1])
        v0, v1 = max(v0, mv), min(v1, mv + mask.shape[0])
    if u0 >= u1 or v0 >= v1:
        return None, "ball outside the depth image"
    patch = depth[v0:v1, u0:u1]
    gu = np.arange(u0, u1, dtype=np.float64)
    gv = np.arange(v0, v1, dtype=np.float64)
    sel = (gu[None, :] - u) ** 2 + (gv[:, None] - v) ** 2 <= rr * rr
    if mask is not None:
        m = mask[v0 - mv : v1 - mv, u0 - mu : u1 - mu]
        if min(m.shape) >= 3:
            m = cv2.erode(m, _K3)
        sel &= m > 0
    n_sel = int(np.count_nonzero(sel))
    valid = sel & (patch > 0) & np.isfinite(patch)
    vi, ui = np.nonzero(valid)
    if n_sel == 0 or len(vi) < max(3, min_valid * n_sel):
        return None, "depth hole on the ball"
    z = patch[vi, ui].astype(np.float64)
    p = unproject_pixels(np.stack([gu[ui], gv[vi]], axis=1), z, intr)
    d = unproject_pixels([[u, v]], [1.0], intr)[0]  # the ray through the circle's centre, at unit depth
    d /= np.linalg.norm(d)
    along = p @ d
    perp2 = np.einsum("ij,ij->i", p, p) - along**2
    s = along + np.sqrt(np.maximum(ball_radius**2 - perp2, 0.0))
    # background seen past the rim pulls the median: drop far outliers, then take it again
    s_med = float(np.median(s))
    keep = np.abs(s - s_med) < max(ball_radius, 3.0 * float(np.median(np.abs(s - s_med))) + 1e-4)
    if keep.sum() >= 3:
        s_med = float(np.median(s[keep]))
        p = p[keep]
    c = s_med * d
    if sphere_fit and mask is not None and len(p) >= 12 and r_px >= 5.0:  # smaller caps are too flat to fit
        c = fit_sphere(p, ball_radius, c)
    return c, ""


def fit_sphere(points: NDArray, radius: float, c0: NDArray, *, iters: int = 5) -> NDArray[np.float64]:
    """Centre of a sphere of known radius through (N, 3) surface points, from the start c0.

    Gauss-Newton on the distances |p - c| - radius; after two steps, points beyond 2.5 robust
    sigmas are dropped. A fit that wanders off (more than a radius from c0) returns c0.
    """
    c0 = np.asarray(c0, dtype=np.float64)
    c = c0.copy()
    pts = points
    for k in range(iters):
        diff = c[None] - pts
        dist = np.sqrt(np.einsum("ij,ij->i", diff, diff)) + 1e-12
        res = dist - radius
        J = diff / dist[:, None]
        try:
            step = np.linalg.solve(J.T @ J, -(J.T @ res))
        except np.linalg.LinAlgError:
            return c0
        c = c + step
        if k == 1:
            diff = c[None] - points
            res_all = np.sqrt(np.einsum("ij,ij->i", diff, diff)) - radius
            sig = 1.4826 * float(np.median(np.abs(res_all))) + 1e-4
            pts = points[np.abs(res_all) <= 2.5 * sig]
            if len(pts) < 8:
                return c0
        elif k > 1 and float(step @ step) < 1e-10:
            break
    if not np.isfinite(c).all() or np.linalg.norm(c - c0) > radius:
        return c0
    return c
