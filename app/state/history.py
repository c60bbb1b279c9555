"""Histories the workbench plots: the tracked (and true) head yaw over a sliding window."""

from __future__ import annotations

from collections import deque
from typing import Optional

import numpy as np
from numpy.typing import NDArray

from hpt4m.geometry import R_to_euler


def head_yaw_deg(T_world_head: NDArray) -> float:
    """Heading of the head (its +x) about the world z axis, degrees in (-180, 180]."""
    return float(np.degrees(R_to_euler(np.asarray(T_world_head)[:3, :3])[0]))


class YawHistory:
    """Tracked (and true) head yaw over the last window_s seconds, for the yaw plot."""

    def __init__(self, window_s: float = 10.0) -> None:
        self.window_s = window_s
        self._rows: deque[tuple[float, float, float]] = deque()

    def add(self, t: float, tracked_deg: Optional[float], true_deg: Optional[float] = None) -> None:
        if self._rows and t < self._rows[-1][0]:
            self._rows.clear()  # a seek or a loop went back in time
        nan = float("nan")
        self._rows.append((t, nan if tracked_deg is None else tracked_deg, nan if true_deg is None else true_deg))
        while self._rows and t - self._rows[0][0] > self.window_s:
            self._rows.popleft()

    def clear(self) -> None:
        self._rows.clear()

    def arrays(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """(t seconds relative to the newest sample, tracked deg, true deg) unwrapped (unwrap_deg); NaN where absent."""
        if not self._rows:
            z = np.zeros(0)
            return z, z.copy(), z.copy()
        a = np.array(self._rows, dtype=np.float64)
        return a[:, 0] - a[-1, 0], unwrap_deg(a[:, 1]), unwrap_deg(a[:, 2])


def unwrap_deg(deg: NDArray) -> NDArray[np.float64]:
    """Angles in degrees without the jumps at +-180 (each step taken the short way); NaN gaps kept. The
    first valid angle stays in (-180, 180], so the curve keeps its meaning when it does not wrap."""
    out = np.asarray(deg, np.float64).copy()
    ok = np.isfinite(out)
    if ok.sum() >= 2:
        out[ok] = np.unwrap(out[ok], period=360.0)
    return out
