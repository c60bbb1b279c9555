"""Hand-made RGB-D frames for the thermal tests: a wall, a box on it, a table with floor below, a known head."""

from __future__ import annotations

import numpy as np

from hpt4m.geometry import look_at_R, make_T
from hpt4m.types import Frame, Intrinsics

INTR = Intrinsics.from_fov(640, 480, 58.0, 45.0)


def wall_frame(t: float = 0.0, index: int = 0, *, wall_z: float = 3.0, box=None, W: int = 640, H: int = 480) -> Frame:
    """A grey wall at depth wall_z; `box` = (u0, v0, u1, v1, z) draws a red box face nearer the camera."""
    intr = INTR if (W, H) == (640, 480) else Intrinsics.from_fov(W, H, 58.0, 45.0)
    depth = np.full((H, W), wall_z, dtype=np.float32)
    color = np.full((H, W, 3), 128, dtype=np.uint8)
    if box is not None:
        u0, v0, u1, v1, z = box
        depth[v0:v1, u0:u1] = z
        color[v0:v1, u0:u1] = (200, 30, 30)
    return Frame(color=color, depth=depth, intrinsics=intr, timestamp=t, index=index)


def head_looking_at(head, target) -> np.ndarray:
    """T_camera_head of a head at `head` (camera frame) whose gaze (+x) points at `target`; up = -y (camera)."""
    head = np.asarray(head, float)
    R = look_at_R(np.asarray(target, float) - head, up=np.array([0.0, -1.0, 0.0]))
    return make_T(R, head)


def pixel_point(u: float, v: float, z: float) -> np.ndarray:
    """Camera-frame point seen at pixel (u, v) and depth z."""
    return np.array([(u - INTR.cx) / INTR.fx * z, (v - INTR.cy) / INTR.fy * z, z])
