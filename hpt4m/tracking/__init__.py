"""Head pose tracking: the orange six-ball helmet (default) or ArUco markers, behind one interface.

    tracker = make_tracker(config.tracker)
    result = tracker.update(frame)   # TrackResult: pose (HeadPose) or None with result.reason
    tracker.reset()                  # after a seek or a new source

Modules, one per step: masks (orange helmet ROI), balls (Hough circles), iris (adaptive colour
ranges), lift (ball centres to 3D), constellation (labelling + rigid fit), filter (One-Euro),
helmet (the pipeline), aruco (the marker tracker), debug (overlay drawing).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..errors import ConfigError
from .base import Tracker

if TYPE_CHECKING:  # config imports tracking.face.config, so no runtime import of config here
    from ..config import TrackerConfig

__all__ = ["Tracker", "make_tracker"]


def make_tracker(cfg: TrackerConfig) -> Tracker:
    """The tracker config.tracker.kind names, built from that config section."""
    if cfg.kind == "helmet":
        from .helmet import HelmetTracker

        return HelmetTracker(cfg)
    if cfg.kind == "aruco":
        from .aruco import ArucoTracker

        return ArucoTracker(cfg)
    if cfg.kind == "face":
        from .face.tracker import FaceTracker
        from .filter import PoseFilter

        pose_filter = PoseFilter(min_cutoff=cfg.filter_min_cutoff, beta=cfg.filter_beta, d_cutoff=cfg.filter_d_cutoff) if cfg.filter else None
        return FaceTracker(cfg.face, pose_filter)
    raise ConfigError(f"tracker.kind: {cfg.kind!r} is not one of helmet, aruco, face")
