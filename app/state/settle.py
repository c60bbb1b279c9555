"""Apply a typed number or a dragged slider once it settles, not at every keystroke or drag step.

viser sends a number box's value at every keystroke (typing 0.5 sends 0, then 0.5) and a slider's at every
drag step. A Settle holds the newest value and applies it when no new one came for `delay_s` (the user
pressed Enter, left the box, or let go of the slider: all of them stop the stream); meanwhile `editing`
tells the panels not to overwrite the box with live values.
"""

from __future__ import annotations

import threading
import time
from typing import Any, Callable, Optional

SETTLE_S = 0.6  # longer than the pause between two keystrokes of one number, shorter than a deliberate wait


class Settle:
    """apply(value, client_id) runs on a timer thread once the value stopped changing for delay_s."""

    def __init__(self, apply: Callable[[Any, Optional[int]], None], delay_s: float = SETTLE_S) -> None:
        self._apply = apply
        self.delay_s = delay_s
        self._lock = threading.Lock()
        self._timer: Optional[threading.Timer] = None
        self._value: Any = None
        self._client: Optional[int] = None
        self._last = -1e9

    def push(self, value: Any, client_id: Optional[int] = None) -> None:
        with self._lock:
            self._value, self._client, self._last = value, client_id, time.monotonic()
            if self._timer is not None:
                self._timer.cancel()
            self._timer = threading.Timer(self.delay_s, self._fire)
            self._timer.daemon = True
            self._timer.start()

    def _fire(self) -> None:
        with self._lock:
            value, client, self._timer = self._value, self._client, None
        self._apply(value, client)

    @property
    def editing(self) -> bool:
        """A value is waiting to settle, or settled a moment ago (its echo must not be overwritten)."""
        with self._lock:
            return self._timer is not None or time.monotonic() - self._last < self.delay_s + 0.5

    def cancel(self) -> None:
        with self._lock:
            if self._timer is not None:
                self._timer.cancel()
                self._timer = None
