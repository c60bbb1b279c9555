"""What the face tracker shows: FaceDetail, the tracker-specific part of a TrackResult (landmarks, box, state)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import cv2
import numpy as np
from numpy.typing import NDArray

STATE_FACE, STATE_DEPTH, STATE_LOST = "face", "depth-only", "lost"
_COLORS = {STATE_FACE: (60, 220, 60), STATE_DEPTH: (240, 180, 40), STATE_LOST: (230, 60, 60)}  # RGB


@dataclass
class FaceDetail:
    """state: face (pose from the landmarks), depth-only (ICP on the head model) or lost.
    landmarks_px (N, 2) image pixels (empty when none); box (u0, v0, u1, v1) the landmark ROI; note: extra words
    (which face of two, colour-only, ...)."""

    state: str = STATE_LOST
    landmarks_px: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 2)))
    box: Optional[tuple[int, int, int, int]] = None
    faces_found: int = 0
    note: str = ""
    fit_rms_mm: Optional[float] = None
    model_points: int = 0

    def status_lines(self) -> list[str]:
        line = f"face tracker: {self.state}"
        if self.fit_rms_mm is not None:
            line += f" (fit {self.fit_rms_mm:.1f} mm)"
        lines = [line, f"landmarks {len(self.landmarks_px)}, faces {self.faces_found}, head model {self.model_points} pts"]
        if self.note:
            lines.append(self.note)
        return lines

    def draw(self, image_rgb: NDArray[np.uint8]) -> NDArray[np.uint8]:
        """The landmarks and ROI box drawn on a copy of the image, coloured by state."""
        out = np.ascontiguousarray(image_rgb).copy()
        col = _COLORS.get(self.state, (255, 255, 255))
        r = max(1, round(out.shape[1] / 640))
        for u, v in np.rint(self.landmarks_px).astype(np.int64):
            cv2.circle(out, (int(u), int(v)), r, col, -1, lineType=cv2.LINE_AA)
        if self.box is not None:
            cv2.rectangle(out, self.box[:2], self.box[2:], col, r)
            cv2.putText(out, self.state, (self.box[0], max(12, self.box[1] - 4)), cv2.FONT_HERSHEY_SIMPLEX,
                        0.45 * r, col, r, cv2.LINE_AA)
        return out
