"""Face detection: MediaPipe's BlazeFace (short- or full-range) with its SSD anchors decoded here.

Input RGB in [-1, 1], letterboxed to the model's square. Each anchor regresses x, y, w, h and six keypoints
(right eye, left eye, nose, mouth, right ear, left ear: the subject's right and left) in input pixels about
the anchor centre (fixed anchor size). Scores are sigmoid(logit clipped to ±100); boxes are merged by
MediaPipe's weighted non-maximum suppression at IoU 0.3.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from .models import TFLiteModel

# model file -> (input size, [(grid size, anchors per cell), ...])
DETECTORS = {
    "short": ("face_detection_short_range.tflite", 128, [(16, 2), (8, 6)]),
    "full": ("face_detection_full_range_sparse.tflite", 192, [(48, 1)]),
}


@dataclass
class FaceBox:
    """One detected face in image pixels."""

    box: NDArray[np.float64]  # (4,) u0, v0, u1, v1
    keypoints: NDArray[np.float64]  # (6, 2) right eye, left eye, nose, mouth, right ear, left ear (u, v)
    score: float

    @property
    def size(self) -> float:
        return float(max(self.box[2] - self.box[0], self.box[3] - self.box[1]))

    @property
    def centre(self) -> NDArray[np.float64]:
        return np.array([(self.box[0] + self.box[2]) / 2, (self.box[1] + self.box[3]) / 2])


def make_anchors(layers: list[tuple[int, int]]) -> NDArray[np.float64]:
    """(N, 2) anchor centres in [0, 1], cell by cell, row-major, `per_cell` copies each (MediaPipe's order)."""
    out = []
    for grid, per_cell in layers:
        c = (np.arange(grid) + 0.5) / grid
        yy, xx = np.meshgrid(c, c, indexing="ij")
        xy = np.stack([xx.ravel(), yy.ravel()], axis=1)
        out.append(np.repeat(xy, per_cell, axis=0))
    return np.concatenate(out)


def decode_boxes(raw: NDArray, logits: NDArray, anchors: NDArray, size: int, min_score: float) -> tuple[NDArray, NDArray]:
    """Raw regressors (N, 16) and logits (N,) -> (M, 16) decoded boxes in [0, 1] input units
    (x0, y0, x1, y1, then 6 keypoints x, y) and (M,) scores, for the anchors scoring at least min_score."""
    scores = 1.0 / (1.0 + np.exp(-np.clip(logits.astype(np.float64), -100.0, 100.0)))
    keep = scores >= min_score
    raw, a, scores = raw[keep].astype(np.float64) / size, anchors[keep], scores[keep]
    cx, cy = raw[:, 0] + a[:, 0], raw[:, 1] + a[:, 1]
    w, h = raw[:, 2], raw[:, 3]
    kp = raw[:, 4:16].reshape(-1, 6, 2) + a[:, None, :]
    boxes = np.concatenate([np.stack([cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2], axis=1), kp.reshape(-1, 12)], axis=1)
    return boxes, scores


def _iou(box: NDArray, boxes: NDArray) -> NDArray[np.float64]:
    x0, y0 = np.maximum(box[0], boxes[:, 0]), np.maximum(box[1], boxes[:, 1])
    x1, y1 = np.minimum(box[2], boxes[:, 2]), np.minimum(box[3], boxes[:, 3])
    inter = np.clip(x1 - x0, 0, None) * np.clip(y1 - y0, 0, None)
    area = lambda b: (b[..., 2] - b[..., 0]) * (b[..., 3] - b[..., 1])  # noqa: E731
    return inter / np.maximum(area(box) + area(boxes) - inter, 1e-12)


def weighted_nms(boxes: NDArray, scores: NDArray, iou: float = 0.3) -> list[tuple[NDArray, float]]:
    """MediaPipe's WEIGHTED suppression: each cluster (IoU > iou with its best box) is averaged, weighted by score."""
    order = np.argsort(-scores)
    boxes, scores = boxes[order], scores[order]
    out = []
    alive = np.ones(len(boxes), dtype=bool)
    for i in range(len(boxes)):
        if not alive[i]:
            continue
        members = alive & (_iou(boxes[i], boxes) > iou)
        members[i] = True
        w = scores[members]
        out.append(((boxes[members] * w[:, None]).sum(0) / w.sum(), float(scores[i])))
        alive &= ~members
    return out


class FaceDetector:
    """BlazeFace on a whole image or a crop of it: `detect(rgb)` -> faces, best first."""

    def __init__(self, kind: str = "full", min_score: float = 0.5, threads: int = 2) -> None:
        name, self.size, layers = DETECTORS[kind]
        self.model = TFLiteModel(name, threads)
        self.anchors = make_anchors(layers)
        self.min_score = min_score

    def detect(self, rgb: NDArray[np.uint8], offset: tuple[int, int] = (0, 0)) -> list[FaceBox]:
        """Faces in `rgb` (H, W, 3) uint8 RGB, in its pixels plus `offset` (u, v) when it is a crop."""
        h, w = rgb.shape[:2]
        s = self.size / max(h, w)  # letterbox: scale the long side to the input, pad the short one
        nw, nh = max(1, round(w * s)), max(1, round(h * s))
        px, py = (self.size - nw) // 2, (self.size - nh) // 2
        canvas = np.zeros((self.size, self.size, 3), np.float32)
        canvas[py:py + nh, px:px + nw] = cv2.resize(rgb, (nw, nh), interpolation=cv2.INTER_AREA)
        raw, logits = self.model.run((canvas / 127.5 - 1.0)[None])
        boxes, scores = decode_boxes(raw[0], logits[0, :, 0], self.anchors, self.size, self.min_score)
        faces = []
        for b, sc in weighted_nms(boxes, scores):
            xy = b.reshape(-1, 2) * self.size  # input pixels
            xy = (xy - [px, py]) / s + offset
            faces.append(FaceBox(box=xy[:2].reshape(4), keypoints=xy[2:], score=sc))
        return faces
