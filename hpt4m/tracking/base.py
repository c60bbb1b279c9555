"""The Tracker interface every head-pose tracker implements (register one with register_tracker)."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

from ..types import Frame, TrackResult


@runtime_checkable
class Tracker(Protocol):
    """Turns frames into head poses. Stateful (filter, learned colours); `reset()` forgets the past."""

    def update(self, frame: Frame) -> TrackResult:
        """Track one frame: a pose in the camera frame, or None with the reason."""
        ...

    def reset(self) -> None:
        """Forget every previous frame (call on a seek or a new source)."""
        ...
