"""3D target accuracy: errors, summaries and the fixation frames, against hand-computed values."""

import numpy as np
import pytest

from hpt4m.evaluation.target import gaze_first_surface
from hpt4m.metrics.target import fixation_mask, summarize_errors, target_errors


def test_a_known_target_error():
    eye = np.zeros((1, 3))
    d, a = target_errors([[2.0, 0.2, 0.0]], [[2.0, 0.0, 0.0]], eye)
    assert d[0] == pytest.approx(0.2)
    assert a[0] == pytest.approx(np.degrees(np.arctan(0.1)))  # 0.2 m across at 2 m
    d, a = target_errors([[1.0, 0.0, 0.0]], [[2.0, 0.0, 0.0]], eye)  # on the same line, 1 m short
    assert d[0] == pytest.approx(1.0) and a[0] == pytest.approx(0.0, abs=1e-6)


def test_summary_by_hand_and_empty():
    s = summarize_errors([0.05, 0.2, np.nan, 0.08], [1.0, 10.0, np.nan, 3.0])
    assert s["frames"] == 4 and s["n"] == 3 and s["coverage"] == pytest.approx(0.75)
    assert s["median_m"] == pytest.approx(0.08) and s["within_share"] == pytest.approx(2 / 3, abs=1e-4)
    assert s["median_deg"] == pytest.approx(3.0)
    assert s["p90_m"] == pytest.approx(np.percentile([0.05, 0.08, 0.2], 90), abs=1e-4)
    e = summarize_errors([], [])
    assert e["median_m"] is None and e["within_share"] is None and e["coverage"] is None  # empty, not zero


def test_fixation_frames_are_the_still_ones():
    t = np.arange(90) / 30.0
    yaw = np.where(t < 1.0, 0.0, np.radians(20.0) * (t - 1.0))  # still for 1 s, then turning at 20 deg/s
    g = np.stack([np.cos(yaw), np.sin(yaw), np.zeros_like(yaw)], axis=1)
    m = fixation_mask(t, g)
    assert m[:20].all() and not m[45:].any()  # the 0.5 s window: still until 0.75 s, turning from 1.25 s
    g[10] = np.nan  # a frame without a pose: the frames whose window ends on it (0.25 s each side) are no fixation
    m = fixation_mask(t, g)
    assert not m[[2, 18]].any() and m[[1, 3, 10, 17, 19]].all()  # the filter reads the window's two ends only


def test_gaze_first_surface_on_a_grazing_plane():
    # a floor of points 1 cm apart at z = 0, the gaze from 1 m up, 45 degrees down: it meets the floor at x = 1
    xs, ys = np.meshgrid(np.arange(0, 200) / 100, np.arange(-20, 21) / 100)
    floor = np.stack([xs.ravel(), ys.ravel(), np.zeros(xs.size)], axis=1)
    d = np.array([1.0, 0.0, -1.0]) / np.sqrt(2)
    hit = gaze_first_surface(floor, np.array([0.0, 0.0, 1.0]), d, radius=0.03)
    assert np.linalg.norm(hit - [1.0, 0.0, 0.0]) < 0.01
    assert gaze_first_surface(floor, np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.0, 1.0]), radius=0.03) is None


def test_gaze_first_surface_stops_where_the_envelope_does():
    wall = np.stack([np.full(81, 5.0), np.linspace(-0.2, 0.2, 81), np.zeros(81)], axis=1)  # a wall 5 m ahead
    o, d = np.zeros(3), np.array([1.0, 0.0, 0.0])
    assert np.allclose(gaze_first_surface(wall, o, d, radius=0.03), [5.0, 0.0, 0.0])
    assert gaze_first_surface(wall, o, d, radius=0.03, max_range=4.0) is None
