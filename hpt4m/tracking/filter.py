"""Temporal filter on the head pose: a One-Euro filter on position and on rotation.

The One-Euro filter (Casiez et al., CHI 2012) is a low-pass whose cutoff rises with speed: at rest
it cuts jitter hard, during a head turn it opens up so the pose does not lag. Rotation is filtered
on the manifold: the step from the filtered rotation to the new measurement is a rotation vector,
which is scaled by the filter gain and applied.
"""

from __future__ import annotations

import math
from typing import Optional

import cv2
import numpy as np
from numpy.typing import NDArray


def rotvec(R: NDArray) -> NDArray[np.float64]:
    """(3,) rotation vector (axis * angle, radians) of a (3, 3) rotation."""
    return cv2.Rodrigues(np.ascontiguousarray(R, dtype=np.float64))[0].reshape(3)


def rotmat(w: NDArray) -> NDArray[np.float64]:
    """(3, 3) rotation of a (3,) rotation vector."""
    return cv2.Rodrigues(np.asarray(w, dtype=np.float64).reshape(3, 1))[0]


def _alpha(cutoff: float, dt: float) -> float:
    tau = 1.0 / (2.0 * math.pi * cutoff)
    return 1.0 / (1.0 + tau / dt)


class PoseFilter:
    """One-Euro filter of a rigid pose over time; holds the filtered pose and its velocity.

    min_cutoff (Hz): cutoff at rest; beta (s/m and s/rad): how fast the cutoff rises with speed;
    d_cutoff (Hz): cutoff of the speed estimate. Rotation speed is weighted by `rot_scale` metres
    per radian so that one beta serves both (the head's radius: a 1 rad turn moves the face ~0.1 m).
    """

    def __init__(self, *, min_cutoff: float = 2.0, beta: float = 4.0, d_cutoff: float = 1.0, rot_scale: float = 0.1) -> None:
        self.min_cutoff = min_cutoff
        self.beta = beta
        self.d_cutoff = d_cutoff
        self.rot_scale = rot_scale
        self.reset()

    @staticmethod
    def from_config(cfg) -> "PoseFilter":
        """From the shared section config.tracker.filter (PoseFilterConfig)."""
        return PoseFilter(min_cutoff=cfg.min_cutoff, beta=cfg.beta, d_cutoff=cfg.d_cutoff)

    def reset(self) -> None:
        self.T: Optional[NDArray[np.float64]] = None  # (4, 4) filtered pose
        self.v = np.zeros(3)  # filtered linear velocity, m/s
        self.w = np.zeros(3)  # filtered angular velocity (camera frame), rad/s
        self.timestamp = 0.0

    def predict(self, timestamp: float) -> Optional[NDArray[np.float64]]:
        """Constant-velocity extrapolation of the filtered pose to `timestamp` (None before the first update)."""
        if self.T is None:
            return None
        dt = max(0.0, timestamp - self.timestamp)
        T = np.eye(4)
        T[:3, :3] = rotmat(self.w * dt) @ self.T[:3, :3]
        T[:3, 3] = self.T[:3, 3] + self.v * dt
        return T

    def update(self, T_meas: NDArray, timestamp: float) -> NDArray[np.float64]:
        """Feed one measured (4, 4) pose; return the filtered pose."""
        T_meas = np.asarray(T_meas, dtype=np.float64)
        if self.T is None:
            self.T = T_meas.copy()
            self.timestamp = timestamp
            return self.T.copy()
        dt = timestamp - self.timestamp
        if dt <= 1e-6:
            dt = 1.0 / 30.0
        # The filter runs on a constant-velocity prediction, so a steady head turn passes without
        # lag; the One-Euro gain only decides how much of the innovation to believe.
        pred = self.predict(timestamp)
        assert pred is not None
        dp = T_meas[:3, 3] - pred[:3, 3]
        dw = rotvec(T_meas[:3, :3] @ pred[:3, :3].T)
        raw_v = (T_meas[:3, 3] - self.T[:3, 3]) / dt
        raw_w = rotvec(T_meas[:3, :3] @ self.T[:3, :3].T) / dt
        ad = _alpha(self.d_cutoff, dt)
        self.v = self.v + ad * (raw_v - self.v)
        self.w = self.w + ad * (raw_w - self.w)
        speed = float(np.linalg.norm(self.v) + self.rot_scale * np.linalg.norm(self.w))
        a = _alpha(self.min_cutoff + self.beta * speed, dt)
        T = np.eye(4)
        T[:3, :3] = rotmat(a * dw) @ pred[:3, :3]
        T[:3, 3] = pred[:3, 3] + a * dp
        self.T = T
        self.timestamp = timestamp
        return T.copy()
