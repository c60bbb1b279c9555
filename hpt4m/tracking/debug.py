"""Debug overlay of one tracking result: the tracker's detail (helmet ROI and balls, markers, ...), pose axes."""

from __future__ import annotations

from typing import Optional

import cv2
import numpy as np
from numpy.typing import NDArray

from ..geometry import project_points, transform_points
from ..types import Frame, TrackResult


def draw_overlay(frame: Frame, result: TrackResult, *, T_truth: Optional[NDArray] = None, axis_length: float = 0.25) -> NDArray[np.uint8]:
    """(H, W, 3) uint8 RGB copy of the frame with the tracker's detail (helmet: ROI white, balls green and
    labelled; ArUco: marker outlines), the tracked head axes (x red, y green, z blue) and, when given, the true gaze axis (thin magenta)."""
    img = np.ascontiguousarray(frame.color.copy())
    intr = frame.intrinsics
    result.draw(img)  # the tracker's own detail: helmet ROI and balls, ArUco outlines, ...

    def axes(T: NDArray, thick: int, colors) -> None:
        pts = transform_points(T, np.array([[0, 0, 0], [axis_length, 0, 0], [0, axis_length, 0], [0, 0, axis_length]], dtype=np.float64))
        uv, z = project_points(pts, intr)
        if np.any(~np.isfinite(uv)):
            return
        o = tuple(int(x) for x in uv[0])
        for k, c in zip(range(1, 4), colors):
            if c is not None:
                cv2.line(img, o, tuple(int(x) for x in uv[k]), c, thick, cv2.LINE_AA)

    if T_truth is not None:
        axes(T_truth, 1, [(255, 0, 255), None, None])
    if result.pose is not None:
        axes(result.pose.T_camera_head, 2, [(255, 0, 0), (0, 255, 0), (0, 0, 255)])
        text = f"conf {result.pose.confidence:.2f}  support {result.pose.support}"
    else:
        text = f"no pose: {result.reason}"
    cv2.putText(img, text, (8, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 0), 1, cv2.LINE_AA)
    return img


def save_overlay(path: str, frame: Frame, result: TrackResult, **kw) -> None:
    """Write draw_overlay(...) as a PNG."""
    cv2.imwrite(str(path), cv2.cvtColor(draw_overlay(frame, result, **kw), cv2.COLOR_RGB2BGR))
