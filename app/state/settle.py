"""Apply a dragged slider once it settles, not at every drag step: Playback's Frame (a seek) and Speed.

viser sends a slider's value at every drag step (and its typed box's at every keystroke). The parameters'
numbers do not settle: they apply on submit only (hpt4m_app.panels.common.ParamForm), since keystrokes that
reach a loaded server seconds apart look settled when they are not; a seek or a speed is always in range, so a
value on the way is harmless there. A Settle holds the newest value and applies it when no new one came for
`delay_s` (the user let go of the slider); meanwhile `editing` tells the panel not to move the slider.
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
