"""Shared fixtures of the tracking tests: a few simulator frames at known head poses."""

from __future__ import annotations

import numpy as np
import pytest

from hpt4m.config import load_config
from tests.helpers import synthetic_frames


@pytest.fixture(scope="session")
def tracker_cfg():
    return load_config().tracker


@pytest.fixture(scope="session")
def sweep_frames():
    """24 consecutive frames of the yaw sweep (head turning, four balls and the blue one in view)."""
    return synthetic_frames("yaw-sweep", range(60, 84))


@pytest.fixture(scope="session")
def turn_frames():
    """Every other frame of turn-360 from side-on (blue ball in view) round to the back of the head."""
    # 12 s a turn at 30 fps starting face-on (world yaw 180°, camera looking along +x): the back of
    # the head faces the camera round frame 180
    return synthetic_frames("turn-360", range(130, 200, 2))


@pytest.fixture(scope="session")
def away_frames():
    """Cold-start frames of subjects facing away from the camera, head bent to a bench (no blue ball in view)."""
    return synthetic_frames("two-balls", [100, 300]) + synthetic_frames("bench", [0])


def ball_pixels(frame, cfg):
    """(M, 2) true pixel centres of the model balls and (M,) their radii in pixels (cfg: config.tracker)."""
    from hpt4m.geometry import project_points, transform_points

    P = np.array([b.position for b in cfg.helmet.balls])
    c = transform_points(frame.truth.T_camera_head, P)
    uv, z = project_points(c, frame.intrinsics)
    return uv, frame.intrinsics.fx * cfg.helmet.ball_radius / z
