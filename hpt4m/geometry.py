"""Rigid transforms, rotations and pinhole (un)projection shared by every stage.

Transforms are (4, 4) float64 matrices named T_to_from: p_to = T_to_from @ p_from.
Quaternions are (w, x, y, z). Euler angles are yaw (about z), pitch (about y), roll (about x),
applied as R = Rz(yaw) @ Ry(pitch) @ Rx(roll), in radians unless a name ends in _deg.
"""

from __future__ import annotations

from typing import Optional

import numpy as np
from numpy.typing import NDArray

from .errors import FrameError
from .types import Frame, Intrinsics


def make_T(R: NDArray, t: NDArray) -> NDArray[np.float64]:
    """(4, 4) transform from a (3, 3) rotation and a (3,) translation."""
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = np.asarray(t, dtype=np.float64).reshape(3)
    return T


def invert_T(T: NDArray) -> NDArray[np.float64]:
    """Inverse of a rigid (4, 4) transform."""
    R, t = T[:3, :3], T[:3, 3]
    return make_T(R.T, -R.T @ t)


def transform_points(T: NDArray, points: NDArray) -> NDArray[np.float64]:
    """Apply a (4, 4) transform to (N, 3) points."""
    points = np.asarray(points, dtype=np.float64)
    return points @ rotation_T(T) + T[:3, 3]


def rotation_T(T: NDArray) -> NDArray[np.float64]:
    """T's rotation transposed, as a C-contiguous (3, 3): `points @ rotation_T(T)` rotates (N, 3) points.

    numpy's matmul takes a slow path for the transposed view `T[:3, :3].T`: 1.5 ms against 0.04 ms for 20k
    points, and 140 ms for a 640x480 image's rays (the moving-camera simulator re-casts them every frame)."""
    return np.ascontiguousarray(T[:3, :3].T)


def rot_x(a: float) -> NDArray[np.float64]:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]], dtype=np.float64)


def rot_y(a: float) -> NDArray[np.float64]:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]], dtype=np.float64)


def rot_z(a: float) -> NDArray[np.float64]:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]], dtype=np.float64)


def euler_to_R(yaw: float, pitch: float = 0.0, roll: float = 0.0) -> NDArray[np.float64]:
    """R = Rz(yaw) Ry(pitch) Rx(roll). With the head frame (x forward, y left, z up) in a z-up
    world, positive yaw turns left and positive pitch looks down."""
    return rot_z(yaw) @ rot_y(pitch) @ rot_x(roll)


def R_to_euler(R: NDArray) -> tuple[float, float, float]:
    """Inverse of euler_to_R: (yaw, pitch, roll) in radians."""
    pitch = float(np.arcsin(np.clip(-R[2, 0], -1.0, 1.0)))
    yaw = float(np.arctan2(R[1, 0], R[0, 0]))
    roll = float(np.arctan2(R[2, 1], R[2, 2]))
    return yaw, pitch, roll


def R_to_quat(R: NDArray) -> NDArray[np.float64]:
    """(w, x, y, z) unit quaternion of a rotation matrix, w >= 0."""
    R = np.asarray(R, dtype=np.float64)
    tr = np.trace(R)
    if tr > 0:
        s = np.sqrt(tr + 1.0) * 2
        q = np.array([0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s])
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = np.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2]) * 2
        q = np.array([(R[2, 1] - R[1, 2]) / s, 0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s])
    elif R[1, 1] > R[2, 2]:
        s = np.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2]) * 2
        q = np.array([(R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s])
    else:
        s = np.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1]) * 2
        q = np.array([(R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s])
    q /= np.linalg.norm(q)
    return q if q[0] >= 0 else -q


def quat_to_R(q: NDArray) -> NDArray[np.float64]:
    """Rotation matrix of a (w, x, y, z) quaternion (normalised first)."""
    w, x, y, z = np.asarray(q, dtype=np.float64) / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def rotation_angle(R_a: NDArray, R_b: NDArray) -> float:
    """Angle in radians of the rotation taking R_b to R_a (geodesic distance on SO(3))."""
    c = (np.trace(R_a.T @ R_b) - 1.0) / 2.0
    return float(np.arccos(np.clip(c, -1.0, 1.0)))


def look_at_R(forward: NDArray, up: NDArray = np.array([0.0, 0.0, 1.0])) -> NDArray[np.float64]:
    """Rotation whose x axis is `forward` and z axis is as close to `up` as possible (head convention)."""
    f = np.asarray(forward, dtype=np.float64)
    f = f / np.linalg.norm(f)
    left = np.cross(up, f)
    if np.linalg.norm(left) < 1e-9:  # looking straight up/down: pick any left
        left = np.cross(np.array([1.0, 0.0, 0.0]) if abs(f[0]) < 0.9 else np.array([0.0, 1.0, 0.0]), f)
    left /= np.linalg.norm(left)
    z = np.cross(f, left)
    return np.stack([f, left, z], axis=1)


def kabsch(model: NDArray, observed: NDArray, weights: NDArray | None = None) -> tuple[NDArray, NDArray, float]:
    """Rigid fit observed ≈ R @ model + t (Kabsch/Umeyama without scale).

    model, observed: (N, 3), N >= 3 (N == 2 gives a rotation ambiguous about their axis).
    Returns (R (3, 3), t (3,), rms residual in the units of the points).
    """
    model = np.asarray(model, dtype=np.float64)
    observed = np.asarray(observed, dtype=np.float64)
    w = np.ones(len(model)) if weights is None else np.asarray(weights, dtype=np.float64)
    w = w / w.sum()
    mc = (w[:, None] * model).sum(0)
    oc = (w[:, None] * observed).sum(0)
    H = (w[:, None] * (model - mc)).T @ (observed - oc)
    U, _, Vt = np.linalg.svd(H)
    d = np.sign(np.linalg.det(Vt.T @ U.T))
    D = np.diag([1.0, 1.0, d if d != 0 else 1.0])
    R = Vt.T @ D @ U.T
    t = oc - R @ mc
    res = observed - (model @ R.T + t)
    rms = float(np.sqrt((w * (res**2).sum(1)).sum()))
    return R, t, rms


def unproject_pixels(uv: NDArray, z: NDArray, intr: Intrinsics, dtype: type = np.float64) -> NDArray:
    """(N, 2) pixels (u, v) at depths (N,) metres -> (N, 3) camera-frame points, computed in `dtype`
    (float32 for display clouds, which go to the browser as float32)."""
    uv = np.asarray(uv, dtype=dtype).reshape(-1, 2)
    z = np.asarray(z, dtype=dtype).reshape(-1)
    x = (uv[:, 0] - intr.cx) / intr.fx * z
    y = (uv[:, 1] - intr.cy) / intr.fy * z
    return np.stack([x, y, z], axis=1)


def project(points: NDArray, intr: Intrinsics, *, min_depth: Optional[float] = None) -> NDArray:
    """(N, 3) camera-frame points -> (N, 2) pixels (u, v) = (x / z * fx + cx, y / z * fy + cy), in the points' dtype.

    The one pinhole projection of the package. Points with z <= 0 get NaN pixels; with `min_depth` (metres), z is
    clamped to at least min_depth instead, so that points behind or at the camera get finite (far off-image)
    pixels, for callers that round them to indices or draw them.
    """
    p = np.asarray(points).reshape(-1, 3)
    z = p[:, 2]
    if min_depth is not None:
        zs = np.maximum(z, min_depth)
        return np.stack([p[:, 0] / zs * intr.fx + intr.cx, p[:, 1] / zs * intr.fy + intr.cy], axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.where(z > 0, p[:, 0] / z * intr.fx + intr.cx, np.nan)
        v = np.where(z > 0, p[:, 1] / z * intr.fy + intr.cy, np.nan)
    return np.stack([u, v], axis=1)


def project_points(points: NDArray, intr: Intrinsics) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(N, 3) camera-frame points -> ((N, 2) pixels (u, v), (N,) depth z), in float64. Points with z <= 0 get NaN
    pixels (see `project`)."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    return project(p, intr), p[:, 2]


def world_camera_pose(frame: Frame, config_T: Optional[list], default: Optional[NDArray] = None) -> NDArray[np.float64]:
    """T_world_camera of a frame, the one fallback order: the source's pose for the frame, else the config's
    camera.T_world_camera (16 numbers, row-major), else `default` (identity: the map's world is the camera frame).

    The simulator's ground truth is not consulted: a source that knows its pose puts it on the frame.
    """
    if frame.T_world_camera is not None:
        return np.asarray(frame.T_world_camera, dtype=np.float64)
    if config_T is not None:
        T = np.asarray(config_T, dtype=np.float64)
        if T.size != 16:
            raise FrameError(f"camera.T_world_camera must hold 16 numbers (row-major 4x4), got {T.size}")
        return T.reshape(4, 4)
    return np.eye(4) if default is None else np.array(default, dtype=np.float64)
