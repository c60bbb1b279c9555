"""Rate limiting and rate measuring for the workbench's engine and UI threads."""

from __future__ import annotations

import time
from collections import deque
from typing import Optional

import numpy as np


class Pacer:
    """Rate limiter: ready(now) is True at most max_hz times a second."""

    def __init__(self, max_hz: float) -> None:
        self.max_hz = float(max_hz)
        self._next = -np.inf

    def ready(self, now: Optional[float] = None) -> bool:
        now = time.monotonic() if now is None else now
        if now < self._next:
            return False
        self._next = max(self._next + 1.0 / self.max_hz, now) if np.isfinite(self._next) else now + 1.0 / self.max_hz
        return True


class RateMeter:
    """Events per second over a sliding window."""

    def __init__(self, window_s: float = 2.0) -> None:
        self.window_s = window_s
        self._t: deque[float] = deque()

    def tick(self, now: Optional[float] = None) -> None:
        now = time.monotonic() if now is None else now
        self._t.append(now)
        while self._t and now - self._t[0] > self.window_s:
            self._t.popleft()

    def rate(self, now: Optional[float] = None) -> float:
        now = time.monotonic() if now is None else now
        while self._t and now - self._t[0] > self.window_s:
            self._t.popleft()
        if len(self._t) < 2:
            return 0.0
        return (len(self._t) - 1) / max(self._t[-1] - self._t[0], 1e-6)
