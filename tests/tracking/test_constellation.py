"""Constellation labelling and rigid fit on synthetic ball points at known poses."""

from __future__ import annotations

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from hpt4m.config import DEFAULT_HELMET_BALLS
from hpt4m.geometry import euler_to_R, kabsch, make_T, rotation_angle, transform_points
from hpt4m.tracking.constellation import HelmetModel, batched_kabsch, fit_constellation
from hpt4m.tracking.evidence import SearchedArea, Torso, ray_clearance
from hpt4m.types import Intrinsics
from tests.helpers import R_CAM_WORLD

MODEL = HelmetModel.from_config(DEFAULT_HELMET_BALLS)
# R_CAM_WORLD: camera frame (x right, y down, z forward) from a z-up world whose x axis is the optical axis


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
    assume(len(yellow) + (blue is not None) >= 3)  # fewer balls in view cannot fix a pose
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


def _searched(depth_m: float) -> SearchedArea:
    """A 640x480 frame searched everywhere that shows no blue (and yellow everywhere, so that no
    yellow ball counts as missing), with every pixel's depth at depth_m."""
    h, w = 480, 640
    intr = Intrinsics(w, h, 525.0, 525.0, 319.5, 239.5)
    hsv = np.zeros((h, w, 3), np.uint8)
    hsv[..., 0], hsv[..., 1], hsv[..., 2] = 30, 200, 200  # yellow
    return SearchedArea.build(
        hsv, np.full((h, w), depth_m, np.float32), (0, 0), intr,
        {"yellow": np.full((h, w), 255, np.uint8), "blue": np.full((h, w), 255, np.uint8)},
        {"yellow": ([20, 50, 30], [50, 255, 255]), "blue": ([85, 50, 20], [145, 255, 255])}, 0.0335,
    )


def test_back_view_is_resolved_by_the_missing_blue_ball():
    """From behind, every turned pose would show the blue ball; with the frame showing none, the back view wins."""
    T = head_pose(30.0)
    vis, c = visible_balls(T)
    yellow = [i for i in vis if MODEL.colors[i] == "yellow"]
    res = fit_constellation(MODEL, c[yellow], None, searched=_searched(4.0))
    assert res.best is not None and res.margin >= 3.0
    assert np.degrees(rotation_angle(res.best.R, T[:3, :3])) < 0.5
    assert res.best.terms["blue_missed"] == 0


def test_back_view_stays_ambiguous_when_something_hides_where_blue_would_be():
    """A surface nearer than any ball in front of the whole helmet: absence proves nothing."""
    T = head_pose(30.0)
    vis, c = visible_balls(T)
    yellow = [i for i in vis if MODEL.colors[i] == "yellow"]
    res = fit_constellation(MODEL, c[yellow], None, searched=_searched(1.0))
    assert res.best is not None and res.margin < 3.0


def test_ray_clearance_front_and_back():
    """Facing the camera the front and face balls show and the back ball is hidden; from behind the reverse."""
    names = list(MODEL.names)
    for yaw, shown, hidden in ((180.0, ("front", "face"), ("back",)), (0.0, ("back",), ("front", "face"))):
        T = head_pose(yaw)
        cl = ray_clearance(T[None, :3, :3], T[None, :3, 3], MODEL.points, shell_centre=np.array([0, 0, 0.04]), shell_radius=0.14)[0][0]
        assert all(cl[names.index(n)] > 0.01 for n in shown) and all(cl[names.index(n)] < -0.01 for n in hidden)


def test_torso_heading_rules_out_a_head_turned_90_degrees_on_the_neck():
    """A broad torso across the view: of the two 90°-apart readings of the yellow balls, the one with the head side-on costs."""
    T = head_pose(10.0)  # facing away
    c = transform_points(T, MODEL.points)
    yellow = [MODEL.names.index(n) for n in ("left", "back", "right", "crown")]
    res = fit_constellation(MODEL, c[yellow], None, torso=Torso(width=0.55, across=np.array([1.0, 0.0, 0.0])), n_ranked=8)
    errs = [np.degrees(rotation_angle(h.R, T[:3, :3])) for h in res.ranked]
    side = [h for h, e in zip(res.ranked, errs) if 60.0 < e < 120.0 and h.R[:, 2] @ T[:3, 2] > 0.99]  # turned about the head axis
    assert side and all(h.terms["body"] == 1 for h in side)
    assert all(h.terms["body"] == 0 for h, e in zip(res.ranked, errs) if (e < 1.0 or e > 170.0) and (h.labels >= 0).all())
    res0 = fit_constellation(MODEL, c[yellow], None, n_ranked=8)
    assert res.margin >= res0.margin
