"""Head pose from the landmarks: a colour-only similarity fit, then a weighted rigid fit on the depth points.

1. Colour: the landmarks' image positions and relative depths, placed at the face's distance, are fitted to the
   canonical face with scale (weighted Procrustes on MediaPipe's landmark basis). This rotation is good to a few
   degrees near frontal but under-estimates large yaw.
2. Depth: with that rotation, cull the landmarks whose surface faces away from the camera (past about 30° yaw the
   nose hides its far wing), then a trimmed Kabsch over every visible lifted landmark: rounds that drop residuals
   beyond max(floor, median). A plain fit on the 33 basis landmarks fails at large yaw (NOTES.md).
The subject's scale (canonical face -> this face) is measured by the depth fits over the first frames and then held.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np
from numpy.typing import NDArray

from ...geometry import kabsch, make_T, rot_z, unproject_pixels
from ...types import Intrinsics
from .models import CanonicalFace

# canonical face axes (x subject's left, y up, z out of the face) -> head frame (x forward, y left, z up):
# the columns are the head axes in face coordinates
R_FACE_HEAD = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])


def umeyama(src: NDArray, dst: NDArray, w: Optional[NDArray] = None) -> tuple[float, NDArray, NDArray]:
    """Weighted similarity dst ≈ s R src + t: (s, R, t)."""
    w = np.ones(len(src)) if w is None else np.asarray(w, dtype=np.float64)
    w = w / w.sum()
    ms, md = w @ src, w @ dst
    a, b = src - ms, dst - md
    H = (w[:, None] * a).T @ b
    U, S, Vt = np.linalg.svd(H)
    d = np.sign(np.linalg.det(Vt.T @ U.T)) or 1.0
    D = np.array([1.0, 1.0, d])
    R = Vt.T @ np.diag(D) @ U.T
    var = (w * (a**2).sum(1)).sum()
    s = float((S * D).sum() / max(var, 1e-18))
    return s, R, md - s * R @ ms


def color_points(uv: NDArray, z_px: NDArray, intr: Intrinsics, distance: float) -> NDArray[np.float64]:
    """Landmarks placed at `distance` (metres): the image rays, with relative depth scaled like x (weak perspective)."""
    p = unproject_pixels(uv, np.full(len(uv), distance), intr)
    p[:, 2] += z_px / intr.fx * distance
    return p


def color_fit(uv: NDArray, z_px: NDArray, intr: Intrinsics, face: CanonicalFace, subject_scale: float,
               distance: Optional[float] = None) -> tuple[NDArray, NDArray, float]:
    """Similarity fit of the canonical basis to the colour landmarks: (R, t, distance used).

    Without a measured distance, it is found from the fitted size: a face `subject_scale` times the canonical one."""
    ids, w = face.basis_ids, face.basis_weights
    d = 1.0 if distance is None else distance
    for _ in range(1 if distance is not None else 2):
        s, R, t = umeyama(face.vertices[ids], color_points(uv[ids], z_px[ids], intr, d), w)
        if distance is None:
            d *= subject_scale / s
    s, R, t = umeyama(face.vertices[ids], color_points(uv[ids], z_px[ids], intr, d), w)
    # rescale the translation to the subject's size at that distance
    return R, t * (subject_scale / s) if distance is None else t, d


def facing_camera(R: NDArray, t: NDArray, face: CanonicalFace, scale: float, min_cos: float) -> NDArray[np.bool_]:
    """(468,) landmarks whose surface normal faces the camera by at least min_cos under the pose (R, t)."""
    p = face.vertices @ (scale * R).T + t
    n = face.normals @ R.T
    return (n * -p).sum(1) / np.maximum(np.linalg.norm(p, axis=1), 1e-9) >= min_cos


@dataclass
class DepthFit:
    R: NDArray[np.float64]
    t: NDArray[np.float64]
    inliers: NDArray[np.bool_]  # (468,)
    rms: float  # metres, over the inliers
    scale: float  # similarity scale of the same inliers (the subject scale it measures)


def depth_fit(points: NDArray, usable: NDArray, weights: NDArray, face: CanonicalFace, scale: float, *,
              rounds: int = 4, floor: float = 0.01, min_points: int = 12) -> Optional[DepthFit]:
    """Trimmed weighted Kabsch of the scaled canonical face to the lifted points (468, 3) where `usable`."""
    keep = usable.copy()
    model = face.vertices * scale
    if keep.sum() < min_points:
        return None
    fit = None  # the Kabsch fit of `keep` as it is now
    for _ in range(rounds):
        R, t, rms = fit = kabsch(model[keep], points[keep], weights[keep])
        res = np.full(len(points), np.inf)
        res[usable] = np.linalg.norm(points[usable] - (model[usable] @ R.T + t), axis=1)
        new = usable & (res <= max(floor, float(np.median(res[keep]))))
        if new.sum() < min_points or np.array_equal(new, keep):
            break  # too few left, or the same inliers again: every further round would repeat this one exactly
        keep, fit = new, None
    R, t, rms = fit if fit is not None else kabsch(model[keep], points[keep], weights[keep])
    s, _, _ = umeyama(face.vertices[keep], points[keep], weights[keep])
    return DepthFit(R=R, t=t, inliers=keep, rms=rms, scale=s)


def flatness(points: NDArray) -> float:
    """RMS distance (metres) of (N, 3) points from their best plane: a few mm for a photo, ~1-2 cm for a face."""
    c = points - points.mean(0)
    return float(np.linalg.svd(c, compute_uv=False)[-1] / np.sqrt(len(points)))


def head_pose(R: NDArray, t: NDArray, scale: float, head_centre_face: NDArray) -> NDArray[np.float64]:
    """(4, 4) T_camera_head from the face pose: the canonical face (scaled) -> camera is (R, t)."""
    return make_T(R @ R_FACE_HEAD, t + R @ (scale * np.asarray(head_centre_face)))


def vertical_turn(T_from: NDArray, T_to: NDArray) -> NDArray[np.float64]:
    """(4, 4) T_from turned about its own vertical (head z) axis by the yaw part of the rotation from T_from to
    T_to, at T_to's position: T_to's turn without its pitch and roll."""
    D = T_from[:3, :3].T @ T_to[:3, :3]
    return make_T(T_from[:3, :3] @ rot_z(float(np.arctan2(D[1, 0], D[0, 0]))), T_to[:3, 3])
