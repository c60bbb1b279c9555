"""Markerless head pose from the face (tracker.kind: face), one module per step.

    models     the shipped MediaPipe .tflite files (hash-checked) in LiteRT, and the canonical face
    detector   BlazeFace with its SSD anchors decoded, weighted NMS, letterbox undone
    landmarks  the 468-point model on a rotated ROI; the ROI from a detection or from the previous landmarks
    lift       landmarks to 3D through depth (small-window median, holes and edges rejected)
    fit        colour-only similarity fit, visibility culling, trimmed weighted Kabsch, head frame
    headmodel  the head's point model built while the face is tracked, and depth-only ICP against it
    detail     FaceDetail: landmarks, box and state (face / depth-only / lost) for the overlay and status panel
    tracker    FaceTracker, the pipeline

Registered (in hpt4m.tracking, by reference) as tracker "face" with its settings under tracker.face.*
(FaceTrackerConfig, config.py); the shared pose filter (tracker.filter) smooths it and tracker.limits bound it.
The package loads its modules on first use: reading the face section (config.py) loads no model runtime.
"""

from __future__ import annotations

from ...lazy import lazy_attributes

__all__ = ["FaceTracker", "FaceTrackerConfig", "make_face_tracker"]


__getattr__, __dir__ = lazy_attributes(__name__, {"FaceTrackerConfig": "config", "FaceTracker": "tracker",
                                                  "make_face_tracker": "tracker"}, globals())
