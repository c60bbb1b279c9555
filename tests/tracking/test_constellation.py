"""Constellation labelling and rigid fit on synthetic ball points at known poses."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from hpt4m.config import DEFAULT_HELMET_BALLS
from hpt4m.geometry import euler_to_R, kabsch, make_T, rotation_angle, transform_points
from hpt4m.tracking.constellation import HelmetModel, batched_kabsch, fit_constellation

MODEL = HelmetModel.from_config(DEFAULT_HELMET_BALLS)
# camera frame (x right, y down, z forward) from a z-up world whose x axis is the optical axis
R_CAM_WORLD = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]])


def head_pose(yaw_deg: float, pitch_deg: float = 0.0, roll_deg: float = 0.0, dist: float = 2.0):
    R = R_CAM_WORLD @ euler_to_R(*np.radians([yaw_deg, pitch_deg, roll_deg]))
    return make_T(R, [0.0, 0.0, dist])


def visible_balls(T, *, cos_min: float = -0.2):
    """Model balls whose outward side faces the camera (what a camera would see)."""
    c = transform_points(T, MODEL.points)
    n = MODEL.points / np.linalg.norm(MODEL.points, axis=1, keepdims=True) @ T[:3, :3].T
    return [i for i in range(len(c)) if float(n[i] @ (-c[i] / np.linalg.norm(c[i]))) > cos_min], c


def test_batched_kabsch_matches_geometry_kabsch():
    rng = np.random.default_rng(0)
    model = rng.normal(size=(5, 3))
    R = euler_to_R(0.3, -0.2, 0.5)
    obs = model @ R.T + [0.1, 0.2, 2.0] + rng.normal(scale=1e-3, size=(5, 3))
    Rb, tb, rb = batched_kabsch(model[None], obs)
    Rk, tk, rk = kabsch(model, obs)
    assert np.allclose(Rb[0], Rk, atol=1e-9) and np.allclose(tb[0], tk, atol=1e-9) and abs(rb[0] - rk) < 1e-9


@settings(max_examples=60, deadline=None)
@given(yaw=st.floats(-180, 180), pitch=st.floats(-20, 20), roll=st.floats(-10, 10), seed=st.integers(0, 10_000))
def test_fit_recovers_pose_from_visible_balls(yaw, pitch, roll, seed):
    """Any heading, ball centres with 1.5 mm noise (the lifting error seen on simulated frames): within 3°."""
    rng = np.random.default_rng(seed)
    T = head_pose(yaw, pitch, roll)
    vis, centres = visible_balls(T)
    obs = centres + rng.normal(scale=0.0015, size=centres.shape)
    yellow = [i for i in vis if MODEL.colors[i] == "yellow"]
    blue = obs[MODEL.blue[0]] if MODEL.blue[0] in vis else None
    if len(yellow) + (blue is not None) < 3:
        return
    prior = T[:3, :3] @ euler_to_R(np.radians(rng.uniform(-8, 8)))  # the previous frame's pose
    res = fit_constellation(MODEL, obs[rng.permutation(yellow)], blue, prior_R=prior)
    assert res.best is not None
    assert np.degrees(rotation_angle(res.best.R, T[:3, :3])) < 3.0
    assert np.linalg.norm(res.best.t - T[:3, 3]) < 0.01


def test_front_view_without_prior_is_unambiguous():
    """Facing the camera the blue ball fixes the labelling: no prior needed."""
    T = head_pose(180.0)  # head +x towards the camera
    vis, c = visible_balls(T)
    yellow = [i for i in vis if MODEL.colors[i] == "yellow"]
    res = fit_constellation(MODEL, c[yellow[::-1]], c[MODEL.blue[0]])
    assert res.best is not None and res.margin > 3.0
    assert np.degrees(rotation_angle(res.best.R, T[:3, :3])) < 0.5
    assert [MODEL.names[i] for i in res.best.labels[:-1]] == [MODEL.names[i] for i in yellow[::-1]]


def test_back_view_is_ambiguous_without_prior_and_resolved_with_it():
    """From behind (no blue) the yellow balls are 90°-symmetric: the prior must pick."""
    T = head_pose(30.0)  # back-left of the head towards the camera
    vis, c = visible_balls(T)
    yellow = [i for i in vis if MODEL.colors[i] == "yellow"]
    assert MODEL.blue[0] not in vis and len(yellow) == 3
    res = fit_constellation(MODEL, c[yellow], None)
    assert res.best is not None and res.margin < 3.0
    res = fit_constellation(MODEL, c[yellow], None, prior_R=T[:3, :3] @ euler_to_R(np.radians(10)))
    assert np.degrees(rotation_angle(res.best.R, T[:3, :3])) < 0.5


def test_wrong_spacing_and_too_few_balls_give_no_fit():
    assert fit_constellation(MODEL, np.array([[0, 0, 2.0]]), None).reason == "one ball"
    assert fit_constellation(MODEL, np.array([[0, 0, 2.0], [0.2, 0, 2.0]]), None).reason == "two balls"
    tri = np.array([[0, 0, 2.0], [0.6, 0, 2.0], [0, 0.6, 2.0]])  # far too big for the helmet
    assert fit_constellation(MODEL, tri, None).best is None


def test_one_outlier_is_dropped():
    T = head_pose(200.0)
    vis, c = visible_balls(T)
    yellow = [i for i in vis if MODEL.colors[i] == "yellow"]
    obs = np.vstack([c[yellow], [[0.5, 0.3, 2.4]]])  # a stray yellow thing
    res = fit_constellation(MODEL, obs, c[MODEL.blue[0]])
    assert res.best is not None and res.best.labels[len(yellow)] == -1
    assert np.degrees(rotation_angle(res.best.R, T[:3, :3])) < 0.5
