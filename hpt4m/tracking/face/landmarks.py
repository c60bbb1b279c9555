"""Face landmarks: MediaPipe's 468-point model on a rotated square crop (the ROI), and the ROI from frame to frame.

The ROI comes from the detector's eye keypoints on a cold start and from the previous frame's landmarks after
that (MediaPipe's own graph): centred on the face box, turned so that the eye line is level, 1.5 times its
longer side. Input RGB in [0, 1] (not [-1, 1]: that still reports presence 1.0 but worsens the pose). Output
(x, y, z) in crop pixels; z (smaller = nearer the camera) is scaled like x and y back to image pixels.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from .detector import FaceBox
from .models import TFLiteModel

INPUT = 192
EYE_CORNERS = (33, 263)  # subject's right and left outer eye corners


@dataclass
class Roi:
    """A rotated square in image pixels: centre (u, v), side, angle (radians, image rotated by -angle to level)."""

    centre: NDArray[np.float64]
    size: float
    angle: float

    def crop_matrix(self, out: int = INPUT) -> NDArray[np.float64]:
        """(2, 3) affine image pixels -> crop pixels."""
        c, s = np.cos(self.angle), np.sin(self.angle)
        k = out / self.size
        R = np.array([[c, s], [-s, c]]) * k  # rotate by -angle, scale
        t = out / 2 - R @ self.centre
        return np.hstack([R, t[:, None]])

    @property
    def box(self) -> tuple[int, int, int, int]:
        """Axis-aligned bounds (u0, v0, u1, v1) of the rotated square."""
        r = self.size / 2 * (abs(np.cos(self.angle)) + abs(np.sin(self.angle)))
        u, v = self.centre
        return int(u - r), int(v - r), int(u + r), int(v + r)


def _angle(right: NDArray, left: NDArray) -> float:
    """Rotation of the eye line (subject's right eye -> left eye, left-to-right in the image when frontal)."""
    d = left - right
    return float(np.arctan2(d[1], d[0]))


def roi_from_detection(face: FaceBox, scale: float = 1.5) -> Roi:
    w, h = face.box[2] - face.box[0], face.box[3] - face.box[1]
    return Roi(centre=face.centre, size=float(max(w, h)) * scale, angle=_angle(face.keypoints[0], face.keypoints[1]))


def roi_from_landmarks(uv: NDArray, scale: float = 1.5) -> Roi:
    """ROI round (468, 2) landmarks: their bounds in the eye-levelled frame, 1.5 times the longer side."""
    a = _angle(uv[EYE_CORNERS[0]], uv[EYE_CORNERS[1]])
    c, s = np.cos(a), np.sin(a)
    R = np.array([[c, s], [-s, c]])
    q = uv @ R.T
    lo, hi = q.min(0), q.max(0)
    centre = R.T @ ((lo + hi) / 2)
    return Roi(centre=centre, size=float((hi - lo).max()) * scale, angle=a)


@dataclass
class Landmarks:
    """468 landmarks in image pixels: uv (468, 2) and z (468,) relative depth in pixel units (smaller = nearer)."""

    uv: NDArray[np.float64]
    z: NDArray[np.float64]
    presence: float
    roi: Roi


class LandmarkModel:
    """`run(rgb, roi)` -> Landmarks (in image pixels)."""

    def __init__(self, threads: int = 2) -> None:
        self.model = TFLiteModel("face_landmark.tflite", threads)

    def run(self, rgb: NDArray[np.uint8], roi: Roi) -> Landmarks:
        M = roi.crop_matrix()
        crop = cv2.warpAffine(rgb, M, (INPUT, INPUT), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT)
        raw, logit = self.model.run((crop.astype(np.float32) / 255.0)[None])
        p = raw.reshape(468, 3).astype(np.float64)
        A, t = M[:, :2], M[:, 2]
        uv = (p[:, :2] - t) @ np.linalg.inv(A).T
        z = p[:, 2] * roi.size / INPUT
        presence = float(1.0 / (1.0 + np.exp(-np.clip(float(logit.ravel()[0]), -100.0, 100.0))))
        return Landmarks(uv=uv, z=z, presence=presence, roi=roi)
