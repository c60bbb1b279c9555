"""The Tracker interface every head-pose tracker implements."""

from __future__ import annotations

from ..types import Frame, TrackResult


class Tracker:
    """Turns frames into head poses. Stateful (filter, learned colours); `reset()` forgets the past."""

    def update(self, frame: Frame) -> TrackResult:
        """Track one frame: a pose in the camera frame, or None with the reason."""
        raise NotImplementedError

    def reset(self) -> None:
        """Forget every previous frame (call on a seek or a new source)."""
        raise NotImplementedError
