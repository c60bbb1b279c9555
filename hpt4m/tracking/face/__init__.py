"""Markerless head pose from the face (tracker.kind: face), one module per step.

    models     the shipped MediaPipe .tflite files (hash-checked) in LiteRT, and the canonical face
    detector   BlazeFace with its SSD anchors decoded, weighted NMS, letterbox undone
    landmarks  the 468-point model on a rotated ROI; the ROI from a detection or from the previous landmarks
    lift       landmarks to 3D through depth (small-window median, holes and edges rejected)
    fit        colour-only similarity fit, visibility culling, trimmed weighted Kabsch, head frame
    headmodel  the head's point model built while the face is tracked, and depth-only ICP against it
    detail     FaceDetail: landmarks, box and state (face / depth-only / lost) for the overlay and status panel
    tracker    FaceTracker, the pipeline

The tracker itself is imported from hpt4m.tracking.face.tracker (it loads LiteRT and Open3D); this package's
import stays light so that the config schema can name FaceTrackerConfig.
"""

from .config import FaceTrackerConfig

__all__ = ["FaceTrackerConfig"]
