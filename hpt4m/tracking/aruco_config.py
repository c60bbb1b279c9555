"""Settings of the ArUco tracker (`tracker.kind: aruco`), under `tracker.aruco.*`. A light module (no OpenCV), so
that loading a config does not load the tracker."""

from __future__ import annotations

from dataclasses import dataclass

from ..schema import param

__all__ = ["ArucoTrackerConfig"]


@dataclass
class ArucoTrackerConfig:
    """ArUco markers on the helmet or on head-worn glasses (kind: aruco)."""

    dictionary: str = param("DICT_4X4_50", "cv2.aruco predefined dictionary of the markers.")
    marker_length: float = param(0.06, "Side of one ArUco marker's black square.", min=0.005, max=1.0, unit="m")
    markers: list = param(
        [{"id": 0, "position": [0.17, 0.0, 0.06], "yaw_deg": 0.0}],
        "ArUco markers on the helmet/glasses: id, centre [x, y, z] in the head frame, and the heading "
        "(about head z, 0 = facing forward) of the marker's outward normal.",
    )
