"""Play/pause/step/seek/speed/loop of a finite source, as state the engine thread polls."""

from __future__ import annotations

import math
import threading
import time
from typing import Optional

import numpy as np

CATCH_UP_S = 0.5  # behind the source's clock by up to this, the engine reads the next frames at once and catches up


class Playback:
    """Play/pause/step/seek/speed/loop for a finite source, as state the engine thread polls.

    Thread-safe: GUI callbacks change it, the engine thread asks due() and take_seek().
    """

    def __init__(self, *, frame_count: Optional[int], fps: float, seekable: bool, loop: bool = True) -> None:
        self.frame_count, self.fps, self.seekable = frame_count, float(fps) or 30.0, seekable
        self.loop = loop
        self.playing = True
        self.speed = 1.0
        self._steps = 0
        self._seek: Optional[int] = None
        self._next_due = 0.0
        self.late = 0  # frames read a period or more after they were due (the engine fell behind the source)
        self.restarts = 0  # times it fell more than CATCH_UP_S behind and the clock restarted
        self._lock = threading.Lock()

    @property
    def is_live(self) -> bool:
        return self.frame_count is None

    def play(self) -> None:
        with self._lock:
            if not self.playing:
                self._next_due = 0.0  # the clock restarts at the next frame; the pause made nothing late
            self.playing = True

    def pause(self) -> None:
        with self._lock:
            self.playing = False

    def step(self, n: int = 1) -> None:
        with self._lock:
            self.playing = False
            self._steps += n

    def seek(self, index: int) -> None:
        if not self.seekable or self.frame_count is None:
            return
        with self._lock:
            self._seek = int(np.clip(index, 0, self.frame_count - 1))
            self._steps += 0 if self.playing else 1  # paused: show the frame sought

    def set_speed(self, speed: float) -> None:
        with self._lock:
            self.speed = float(np.clip(speed, 0.05, 16.0))

    def has_seek(self) -> bool:
        """A seek is waiting (a replay in progress gives way to it)."""
        with self._lock:
            return self._seek is not None

    def take_seek(self) -> Optional[int]:
        with self._lock:
            s, self._seek = self._seek, None
            return s

    def due(self, now: Optional[float] = None) -> float:
        """Seconds to wait before the next frame should be read (0 = read now; inf = paused, nothing to do)."""
        now = time.monotonic() if now is None else now
        with self._lock:
            if self.is_live:
                return 0.0
            if self._steps > 0:
                return 0.0
            if not self.playing:
                return math.inf
            return max(0.0, self._next_due - now)

    def consumed(self, now: Optional[float] = None) -> None:
        """The engine thread read one frame. A frame read late does not move the clock: the next ones are due at
        once, so the engine catches up on the frames after a slow one, as it would on a camera's buffered frames.
        Only when it falls more than CATCH_UP_S behind does the clock restart from now (a finite source loses no
        frame; those are the frames a live camera would have dropped)."""
        now = time.monotonic() if now is None else now
        with self._lock:
            if self._steps > 0:
                self._steps -= 1
            period = 1.0 / (self.fps * self.speed)
            lag = now - self._next_due
            counted = self._next_due > 0 and self.playing  # not the first frame, nor a step while paused
            if self._next_due <= 0 or lag > CATCH_UP_S:
                self.restarts += counted and lag > CATCH_UP_S
                self._next_due = now + period
            else:
                self._next_due += period
            self.late += counted and lag >= period

    def at_end(self) -> bool:
        """The source ran out: True = seek to 0 and go on (loop), False = pause."""
        with self._lock:
            if self.loop and self.seekable:
                return True
            self.playing = False
            self._steps = 0
            return False
