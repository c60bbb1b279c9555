"""The thermal map's view of one frame: the depth image sampled on a strided pixel grid, unprojected, with the
subject's own body taken out.

Points are kept as columns (x, y, z arrays) rather than an (N, 3) array: the arithmetic on them is faster.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Optional

import numpy as np
from numpy.typing import NDArray

from ..geometry import invert_T
from ..types import Intrinsics

if TYPE_CHECKING:
    from ..config import ThermalConfig


@dataclass(frozen=True)
class SampleGrid:
    """A strided pixel grid of one camera (all arrays flat, G = rows * cols pixels)."""

    key: tuple  # (intrinsics, stride, phase): caches of per-pixel state are keyed on it
    stride: int
    shape: tuple[int, int]  # (rows, cols)
    offset: tuple[int, int]  # (u0, v0): full-resolution pixel of grid cell (0, 0)
    flat: NDArray[np.intp]  # (G,) flat full-resolution pixel index
    ray_x: NDArray[np.float32]  # (G,) x / z of each pixel's ray
    ray_y: NDArray[np.float32]  # (G,) y / z
    u: NDArray[np.intp]  # (G,) full-resolution column
    v: NDArray[np.intp]  # (G,) full-resolution row


def sample_grid(intr: Intrinsics, stride: int, phase: int) -> SampleGrid:
    """The grid of every `stride`-th pixel, starting at pixel divmod(phase, stride) = (v0, u0)."""
    v0, u0 = divmod(phase, stride)
    v, u = np.mgrid[v0 : intr.height : stride, u0 : intr.width : stride]
    shape = v.shape
    u, v = u.ravel().astype(np.intp), v.ravel().astype(np.intp)
    gx = ((u - intr.cx) / intr.fx).astype(np.float32)
    gy = ((v - intr.cy) / intr.fy).astype(np.float32)
    return SampleGrid((intr, stride, phase), stride, shape, (u0, v0), v * intr.width + u, gx, gy, u, v)


@dataclass
class DepthSample:
    """One frame on a sampling grid: every valid depth pixel, and the points kept for the map (off the body)."""

    grid: SampleGrid
    intr: Intrinsics
    depth: NDArray[np.float32]  # (G,) metres at each grid pixel, as measured (0 or NaN: no return)
    valid: NDArray[np.bool_]  # (G,) depth within [depth_min, depth_max]
    valid_idx: NDArray[np.intp]  # (V,) grid indices of the valid pixels
    valid_depth: NDArray[np.float32]  # (V,) their depth
    body: Optional[NDArray[np.bool_]]  # (V,) valid pixels on the subject's own body (None: no head, or no body test)
    idx: NDArray[np.intp]  # (M,) grid indices of the kept points: valid and off the body
    xc: NDArray[np.float32]  # (M,) kept points, camera frame, metres
    yc: NDArray[np.float32]
    zc: NDArray[np.float32]
    x: NDArray[np.float32]  # (M,) kept points, world frame, metres (the same arrays as xc.. for an identity pose)
    y: NDArray[np.float32]
    z: NDArray[np.float32]
    T_world_camera: NDArray[np.float64]  # (4, 4)
    identity: bool  # T_world_camera is the identity (the world is the camera frame)
    head_camera: Optional[NDArray[np.float32]]  # (3,) head centre, camera frame (None: no head this frame)
    gaze_camera: Optional[NDArray[np.float32]]  # (3,) gaze direction (head +x), camera frame
    measured: NDArray[np.float32]  # (G,) depth at each grid pixel where valid, 0 elsewhere (read, never written)

    @cached_property
    def T_camera_world(self) -> NDArray[np.float64]:
        """(4, 4) inverse of T_world_camera, computed once when a step needs it."""
        return invert_T(self.T_world_camera)

    @property
    def n_body(self) -> int:
        return 0 if self.body is None else int(np.count_nonzero(self.body))


def head_in_camera(T_camera_head: Optional[NDArray]) -> tuple[Optional[NDArray], Optional[NDArray]]:
    """(head centre (3,), gaze direction (3,)) float32 in the camera frame, or (None, None) without a usable pose."""
    if T_camera_head is None:
        return None, None
    T_camera_head = np.asarray(T_camera_head, dtype=np.float64)
    if T_camera_head.shape != (4, 4) or not np.all(np.isfinite(T_camera_head)):
        return None, None
    return T_camera_head[:3, 3].astype(np.float32), T_camera_head[:3, 0].astype(np.float32)


def body_mask(x: NDArray, y: NDArray, z: NDArray, head: NDArray, up: NDArray, radius: float) -> NDArray[np.bool_]:
    """(N,) True for camera-frame points (x, y, z columns) within `radius` of the head (3,), or of the column
    straight below it along the unit `up` (3,): the subject's own head and body, which get no heat."""
    rx, ry, rz = x - head[0], y - head[1], z - head[2]
    h = rx * up[0] + ry * up[1] + rz * up[2]
    r2 = rx * rx + ry * ry + rz * rz
    rb2 = np.float32(radius**2)
    return (r2 <= rb2) | ((h < 0) & (r2 - h * h <= rb2))


def to_world(x: NDArray, y: NDArray, z: NDArray, T_world_camera: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    """Camera-frame columns to world-frame columns by T_world_camera (4, 4), in float32."""
    R, t = T_world_camera[:3, :3].astype(np.float32), T_world_camera[:3, 3].astype(np.float32)
    return (R[0, 0] * x + R[0, 1] * y + R[0, 2] * z + t[0], R[1, 0] * x + R[1, 1] * y + R[1, 2] * z + t[1],
            R[2, 0] * x + R[2, 1] * y + R[2, 2] * z + t[2])


REFERENCE_PIXELS = 640 * 480  # thermal.stride counts at this image size (thermal.stride_scaling: area)


def effective_stride(cfg: "ThermalConfig", intr: Optional[Intrinsics]) -> int:
    """The pixel stride the map samples a frame of `intr` with: cfg.stride as it is, or with
    stride_scaling "area" scaled by sqrt(W * H / (640 * 480)) so every resolution sends about as many rays into the map
    (640x480: 4, 848x480: 5, 1280x720: 7). 1..16. intr None: cfg.stride.

    It only grows: a frame smaller than 640x480 keeps cfg.stride. Its points are already fewer and coarser, and a
    stride of 1 there (160x120) would map 16x the rays of before for nothing a larger stride misses, and change
    where a gaze's first mapped surface falls (two-balls at 160 px: 6.2 cm from the fixated point instead of 3.7)."""
    s = int(cfg.stride)
    if intr is None or cfg.stride_scaling != "area":
        return max(1, s)
    scale = max(1.0, float(np.sqrt(intr.width * intr.height / REFERENCE_PIXELS)))
    return int(np.clip(round(s * scale), 1, 16))
