"""Which pixels form the display cloud, and the poses of scene nodes. Cloud points are in the camera frame
(OpenCV: x right, y down, z forward)."""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass
from typing import Optional

import numpy as np
from numpy.typing import NDArray

from hpt4m.geometry import R_to_quat, unproject_pixels
from hpt4m.types import Intrinsics


def auto_decimation(width: int, height: int, max_points: int) -> int:
    """Smallest pixel stride that keeps a (height, width) frame at or under max_points points."""
    return max(1, int(math.ceil(math.sqrt(width * height / max(1, max_points)))))


def cloud_points(depth: NDArray, intrinsics: Intrinsics, flat_idx: NDArray) -> NDArray[np.float32]:
    """(K,) flat pixel indices of a (H, W) depth image in metres -> (K, 3) float32 camera-frame points."""
    v, u = np.divmod(flat_idx, depth.shape[1])
    return unproject_pixels(np.stack([u, v], axis=1), depth.reshape(-1)[flat_idx], intrinsics, dtype=np.float32)


@dataclass
class CloudSample:
    """The display cloud of one frame."""

    flat_idx: NDArray[np.int64]  # (K,) pixel indices (v * W + u) the cloud's points come from
    points: Optional[NDArray[np.float32]]  # (K, 3) camera frame, metres; None = geometry unchanged, send colours only
    # the depth moved but the geometry was held back (geometry_hz): what is on screen is an older frame's shape, and
    # whatever is drawn on it (the head, the gaze) must stay with that frame, or it drifts off the body
    stale: bool = False


class CloudSampler:
    """Decides which pixels form the display cloud and when its geometry must be resent.

    A static camera sees (mostly) static geometry, so points are sent once and then only colours change.
    The geometry is resent when more than `refresh_fraction` of the sampled pixels moved by more than `tol`
    metres (someone walked through), at most `geometry_hz` times a second, or when the stride changes.
    """

    def __init__(self, *, step: int = 1, depth_min: float = 0.0, depth_max: float = np.inf,
                 tol: float = 0.05, refresh_fraction: float = 0.01, geometry_hz: float = 5.0) -> None:
        self.step = int(step)
        self.depth_min, self.depth_max = float(depth_min), float(depth_max)
        self.tol, self.refresh_fraction, self.geometry_hz = tol, refresh_fraction, geometry_hz
        self._ref: Optional[NDArray[np.float32]] = None  # (K,) depth of the sent points
        self._idx: Optional[NDArray[np.int64]] = None
        self._shape: Optional[tuple] = None
        self._last_geometry = -np.inf
        self.geometry_sends = 0
        # invalidate() comes from the engine thread (a seek, a new source) while the UI thread samples: without
        # the lock, _idx could turn None between sample()'s check and its use (the scene update's TypeError)
        self._lock = threading.Lock()

    def set_step(self, step: int) -> None:
        with self._lock:
            if int(step) != self.step:
                self.step = max(1, int(step))
                self._idx = None

    def invalidate(self) -> None:
        """Force the next sample to resend geometry (a seek, a new source, a new client). Any thread."""
        with self._lock:
            self._idx = None

    def sample(self, depth: NDArray[np.float32], intrinsics: Intrinsics, now: Optional[float] = None) -> CloudSample:
        """depth: (H, W) metres, 0 = no return. now: seconds (monotonic), for the geometry rate limit."""
        now = time.monotonic() if now is None else now
        with self._lock:
            return self._sample(depth, intrinsics, now)

    def _sample(self, depth: NDArray[np.float32], intrinsics: Intrinsics, now: float) -> CloudSample:
        h, w = depth.shape
        if self._idx is not None and self._shape == (h, w):
            d = depth.reshape(-1)[self._idx]
            moved = np.abs(d - self._ref) > self.tol
            if moved.mean() <= self.refresh_fraction:
                return CloudSample(self._idx, None)
            if now - self._last_geometry < 1.0 / self.geometry_hz:
                return CloudSample(self._idx, None, stale=True)
        vv, uu = np.mgrid[0:h:self.step, 0:w:self.step]
        grid = (vv * w + uu).reshape(-1)
        d = depth.reshape(-1)[grid]
        keep = (d > max(self.depth_min, 1e-6)) & (d <= self.depth_max)
        self._idx = grid[keep].astype(np.int64)
        self._ref = d[keep].astype(np.float32)
        self._shape = (h, w)
        self._last_geometry = now
        self.geometry_sends += 1
        return CloudSample(self._idx, cloud_points(depth, intrinsics, self._idx))


def T_to_wxyz_position(T: NDArray) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(4, 4) transform -> ((w, x, y, z) quaternion, (3,) translation) as viser nodes take them."""
    T = np.asarray(T, dtype=np.float64)
    return R_to_quat(T[:3, :3]), T[:3, 3].copy()


def gaze_cylinder_pose(T_camera_head: NDArray, length: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Pose of a cylinder (axis along its local z, centred) that spans `length` metres along the gaze (head +x)."""
    T = np.asarray(T_camera_head, dtype=np.float64)
    x, y, z = T[:3, 0], T[:3, 1], T[:3, 2]
    # local (x, y, z) of the cylinder = head (y, z, x): a right-handed frame whose z is the gaze
    R = np.stack([y, z, x], axis=1)
    return R_to_quat(R), T[:3, 3] + x * (length / 2.0)


def gaze_length(T_world_head: NDArray, points_world: Optional[NDArray], max_range: float, *,
                radius: float = 0.06, min_range: float = 0.2) -> float:
    """How far the gaze (head +x) runs before it meets the first surface: the nearest of the (M, 3) world
    points within `radius` of the gaze ray, beyond `min_range` (the head's own surroundings); when it meets none,
    where it leaves the box of what the camera sees (it would run on through the walls), at most max_range."""
    if points_world is None or len(points_world) == 0:
        return float(max_range)
    T = np.asarray(T_world_head, np.float64)
    o, d = T[:3, 3], T[:3, 0] / max(np.linalg.norm(T[:3, 0]), 1e-12)
    pts = np.asarray(points_world, np.float64)
    rel = pts - o
    along = rel @ d
    perp2 = np.einsum("ij,ij->i", rel, rel) - along ** 2
    hit = (along > min_range) & (along < max_range) & (perp2 < radius ** 2)
    if hit.any():
        return float(along[hit].min())
    return min(float(max_range), box_exit(o, d, pts.min(axis=0), pts.max(axis=0)))


def box_exit(origin: NDArray, direction: NDArray, lo: NDArray, hi: NDArray) -> float:
    """Distance along the unit `direction` from `origin` to where the ray leaves the axis-aligned box [lo, hi]
    (inf when the origin is outside it: no bound to give)."""
    if np.any(origin < lo) or np.any(origin > hi):
        return float("inf")
    safe = np.where(direction == 0, 1.0, direction)  # an axis the ray runs along never bounds it
    far = np.where(direction > 0, (hi - origin) / safe, np.where(direction < 0, (lo - origin) / safe, np.inf))
    return float(far.min())
