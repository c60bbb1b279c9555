"""Negative evidence: which balls a pose hypothesis puts in view, and whether the frame shows them absent.

The yellow balls are four-fold symmetric about the head's up axis, so from behind (no blue ball
found) their shape alone cannot tell the true pose from the same pose turned 90°, 180° or 270°.
What can: each of those turned poses puts the blue face ball somewhere the camera would see it (in
front of the helmet, or in profile above a side of the brim), and the frame shows no blue there.
That is the thesis's point of the blue ball (3.3): "for the front side to be differentiated from
the rear".

A ball is *plainly visible* under a hypothesis when the helmet (its shell, a sphere round the
shell centre above the brim; the smaller head below it) does not block the camera ray to it with
some margin, and its outward side (from the shell centre) is not turned away from the camera
beyond a margin. It is *missing* when, in addition, the detector searched the pixel it projects to
(the ROI for yellow, the periscope for blue), nothing nearer than the ball stands in front of it
there (depth), and hardly any pixel round it has even a loosely defined version of its colour.
Missing is evidence; anything less certain (outside the search region or the image, occluded,
colour-ish pixels the detector did not take) is none.

Seen from behind with the head bent forward (a subject looking down at a bench, the camera lower
than the head), the back view and the same head turned 90° on its axis (then rolled sideways)
both hide the blue ball. The torso tells them apart: seen broad, its visible surface lies along
the shoulder line, and a head turned 90° on the neck from it is implausible (find_torso).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import cv2
import numpy as np
from numpy.typing import NDArray

from ..geometry import project, unproject_pixels
from ..types import Intrinsics


def _sphere_clearance(ray: NDArray, dist: NDArray, s: NDArray, r: float) -> tuple[NDArray, NDArray]:
    """Signed clearance (metres; > 0 seen) of ray-centre points `dist` along unit rays (K, M, 3)
    past a sphere of radius r at s (K, 3), and the depth along each ray of its closest approach."""
    a = np.einsum("kmi,ki->km", ray, s)
    p = np.sqrt(np.maximum((s * s).sum(-1)[:, None] - a * a, 0.0))
    entry = a - np.sqrt(np.maximum(r * r - p * p, 0.0))
    return np.maximum(p - r, entry - dist), a


def ray_clearance(
    R: NDArray,
    t: NDArray,
    points: NDArray,
    *,
    shell_centre: NDArray,
    shell_radius: float,
    head_radius: float = 0.095,
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """(K, M) signed clearance, metres, of the camera ray to model ball m under hypothesis k past
    the helmet: > 0 the ray passes the helmet (or reaches the ball before it) by that much, < 0 the
    helmet hides the ball by that much; and (K, M) whether the ray passes under the brim.

    R: (K, 3, 3), t: (K, 3) head -> camera; points: (M, 3) ball centres in the head frame, metres.
    The helmet is its shell, a sphere of `shell_radius` round `shell_centre` (head frame) above the
    brim plane (z of the shell centre), and the head below it, a sphere of `head_radius` round the
    shell centre dropped by 0.05 m: a ray that passes the shell centre below the brim (a camera
    under the peak of a head bent forward) sees past the smaller head.
    """
    centres = np.einsum("kij,mj->kmi", R, points) + t[:, None]  # (K, M, 3)
    dist = np.linalg.norm(centres, axis=-1)  # (K, M)
    ray = centres / dist[..., None]
    c = np.asarray(shell_centre, dtype=np.float64)
    s = R @ c + t  # (K, 3)
    clear, a = _sphere_clearance(ray, dist, s, shell_radius)
    # Where along the ray it passes the shell centre: above or below the brim plane (head z)?
    closest = a[..., None] * ray - s[:, None]  # (K, M, 3) camera frame, from the shell centre
    below = np.einsum("kmi,ki->km", closest, R[:, :, 2]) < 0.0
    if below.any():
        h = R @ (c - np.array([0.0, 0.0, 0.05])) + t
        clear_h, _ = _sphere_clearance(ray, dist, h, head_radius)
        clear = np.where(below, clear_h, clear)
    return clear, below


def outward_cos(R: NDArray, t: NDArray, points: NDArray, *, centre: NDArray) -> NDArray[np.float64]:
    """(K, M) cosine between ball m's outward direction from `centre` (head frame) and the
    direction from the ball to the camera, under hypothesis k (R: (K, 3, 3), t: (K, 3))."""
    centres = np.einsum("kij,mj->kmi", R, points) + t[:, None]
    radial = points - np.asarray(centre, dtype=np.float64)
    outward = np.einsum("kij,mj->kmi", R, radial / np.linalg.norm(radial, axis=1, keepdims=True))
    return -(outward * centres).sum(-1) / np.linalg.norm(centres, axis=-1)


@dataclass(frozen=True)
class SearchedArea:
    """Where, in this frame, each ball colour was searched for, and what the pixels there show.

    All arrays are of the ROI (origin = its top-left pixel in the full image).
    """

    intrinsics: Intrinsics  # of the full image
    origin: tuple[int, int]  # (u0, v0) full-image pixel of the ROI's top left
    searched: dict[str, NDArray[np.uint8]]  # colour -> (h, w) non-zero where the detector looked for it
    loose_integral: dict[str, NDArray[np.int32]]  # colour -> (h + 1, w + 1) integral of loose-colour pixels
    depth: NDArray[np.float32]  # (h, w) metres, 0 = no return
    ball_radius: float  # metres
    occluder_margin: float = 0.05  # metres: a surface this much nearer than the ball's front hides it
    max_color_fraction: float = 0.1  # more loose-colour pixels than this round the ball: not absent

    @staticmethod
    def build(
        hsv: NDArray[np.uint8],
        depth: NDArray[np.float32],
        origin: tuple[int, int],
        intrinsics,
        searched: dict[str, NDArray[np.uint8]],
        loose_ranges: dict[str, tuple],
        ball_radius: float,
    ) -> "SearchedArea":
        """From the ROI's (h, w, 3) HSV image, its (h, w) depth, the searched masks and, per colour,
        a loose (lo, hi) HSV range (wider than the detector's, so that a ball it missed still shows)."""
        from .masks import hsv_mask

        loose = {c: cv2.integral(hsv_mask(hsv, lo, hi) // 255) for c, (lo, hi) in loose_ranges.items()}
        return SearchedArea(
            intrinsics=intrinsics, origin=origin,
            searched=searched, loose_integral=loose, depth=depth, ball_radius=ball_radius,
        )

    def missing(self, color: str, centres: NDArray) -> NDArray[np.bool_]:
        """(K,) whether a `color` ball at each of the (K, 3) camera-frame centres would have been seen
        and is plainly absent (see the module docstring); False where the frame cannot tell."""
        centres = np.asarray(centres, dtype=np.float64).reshape(-1, 3)
        K = len(centres)
        out = np.zeros(K, dtype=bool)
        if color not in self.searched or color not in self.loose_integral:
            return out
        z = centres[:, 2]
        front = z > 0.05
        zs = np.where(front, z, 1.0)
        uv = project(np.column_stack([centres[:, :2], zs]), self.intrinsics)
        u, v = uv[:, 0] - self.origin[0], uv[:, 1] - self.origin[1]
        r = 0.8 * 0.5 * (self.intrinsics.fx + self.intrinsics.fy) * self.ball_radius / zs
        h, w = self.depth.shape
        inside = front & (u - r >= 0) & (v - r >= 0) & (u + r < w) & (v + r < h)
        if not inside.any():
            return out
        ui = np.clip(np.round(u).astype(np.intp), 0, w - 1)
        vi = np.clip(np.round(v).astype(np.intp), 0, h - 1)
        looked = self.searched[color][vi, ui] > 0
        d = self.depth[vi, ui]
        occluded = (d > 0) & (d < z - self.ball_radius - self.occluder_margin)
        a0 = np.clip(np.floor(u - r).astype(np.intp), 0, w)
        a1 = np.clip(np.ceil(u + r).astype(np.intp) + 1, 0, w)
        b0 = np.clip(np.floor(v - r).astype(np.intp), 0, h)
        b1 = np.clip(np.ceil(v + r).astype(np.intp) + 1, 0, h)
        I = self.loose_integral[color]
        n = (I[b1, a1] - I[b0, a1] - I[b1, a0] + I[b0, a0]).astype(np.float64)
        area = np.maximum((a1 - a0) * (b1 - b0), 1)
        return inside & looked & ~occluded & (n / area <= self.max_color_fraction)


@dataclass(frozen=True)
class Torso:
    """The subject's torso under the head, as the depth image shows it."""

    width: float  # metres: apparent width with the arms (front/back-on about 0.5, side-on about 0.25)
    across: NDArray[np.float64]  # (3,) unit direction of its visible surface, level, camera frame (the shoulder line when broad)


def find_torso(
    depth: NDArray[np.float32],
    intr,
    head: NDArray,
    *,
    below: tuple[float, float] = (0.32, 0.5),
    depth_window: float = 0.3,
    max_gap_px: int = 3,
    rows: int = 5,
) -> Optional[Torso]:
    """The torso under the head (its apparent width and the direction of its visible surface), or None.

    depth: (H, W) metres (0 = no return); head: (3,) head centre in the camera frame. Rows of the
    image `below` metres under the head (camera -y is up) are scanned for the run of pixels within
    `depth_window` of the head's depth that holds the column under the head (gaps of up to
    `max_gap_px` bridged). The width is the median run width; the direction, the principal axis of
    the runs' points in the camera's x-z plane. A body seen front- or back-on shows its shoulders
    (about 0.5 m with the arms) and the visible surface lies along the shoulder line. None when the
    body is not in view, hidden, or cut by the image border.
    """
    x, y, z = (float(v) for v in head)
    if z <= 0.1:
        return None
    H, W = depth.shape
    u = int(round(float(project(np.array([[x, y, z]]), intr)[0, 0])))
    if not 0 <= u < W:
        return None
    widths, pts = [], []
    for dy in np.linspace(below[0], below[1], rows):
        v = int(round(float(project(np.array([[x, y + dy, z]]), intr)[0, 1])))
        if not 0 <= v < H:
            continue
        d = depth[v].astype(np.float64)
        on = np.abs(d - z) < depth_window
        if not on[max(0, u - max_gap_px) : u + max_gap_px + 1].any():
            continue
        if max_gap_px > 0:  # bridge short gaps, then the run round u
            on = cv2.morphologyEx(on.astype(np.uint8)[None], cv2.MORPH_CLOSE, np.ones((1, 2 * max_gap_px + 1), np.uint8))[0] > 0
        idx = np.flatnonzero(~on)
        left = idx[idx < u]
        right = idx[idx > u]
        a = int(left[-1]) + 1 if len(left) else 0
        b = int(right[0]) if len(right) else W
        if a == 0 or b == W:
            continue  # cut by the border: the width is unknown
        widths.append((b - a) * z / intr.fx)
        cols = np.arange(a, b)
        dd = d[a:b]
        ok = np.abs(dd - z) < depth_window
        pts.append(unproject_pixels(np.stack([cols[ok], np.full(int(ok.sum()), v)], axis=1), dd[ok], intr)[:, [0, 2]])
    if not widths:
        return None
    P = np.concatenate(pts)
    if len(P) < 5:
        return None
    P = P - P.mean(axis=0)
    _, _, Vt = np.linalg.svd(P, full_matrices=False)
    return Torso(width=float(np.median(widths)), across=np.array([Vt[0, 0], 0.0, Vt[0, 1]]))
