"""Fixtures of the face tracker's tests: the real portraits, and a textured face render of one of them."""

from __future__ import annotations

import numpy as np
import pytest

from hpt4m.config import Config

from .facerender import FaceScene, portrait, portrait_landmarks


@pytest.fixture(scope="session")
def obama():
    return portrait("obama")


@pytest.fixture(scope="session")
def biden():
    return portrait("biden")


@pytest.fixture(scope="session")
def face_scene(obama):
    return FaceScene(obama, portrait_landmarks(obama))


def make_face_tracker(**face_overrides):
    from hpt4m.tracking import make_tracker

    cfg = Config()
    cfg.tracker.kind = "face"
    cfg.tracker.filter.enabled = False
    for k, v in face_overrides.items():
        setattr(cfg.tracker.section("face"), k, v)
    return make_tracker(cfg.tracker)


@pytest.fixture
def face_tracker():
    return make_face_tracker()


def frontal_R() -> np.ndarray:
    """Head rotation of a subject facing the camera squarely (head x -> camera -z, y -> +x, z -> -y)."""
    return np.stack([[0, 0, -1.0], [1.0, 0, 0], [0, -1.0, 0]], axis=1)
