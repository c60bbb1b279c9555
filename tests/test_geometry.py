"""hpt4m.geometry: rigid transforms, rotations and pinhole (un)projection, by known answers and round trips."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hpt4m.errors import FrameError
from hpt4m.geometry import (R_to_euler, R_to_quat, euler_to_R, invert_T, kabsch, look_at_R, make_T, project, project_points,
                            quat_to_R, rot_x, rot_y, rot_z, rotation_angle, transform_points, unproject_pixels,
                            world_camera_pose)
from hpt4m.types import Frame, Intrinsics

INTR = Intrinsics(640, 480, 500.0, 510.0, 319.5, 239.5)
PROPS = settings(max_examples=150, deadline=None)

finite = st.floats(-5.0, 5.0, allow_nan=False, allow_infinity=False)
angles = st.floats(-math.pi, math.pi, allow_nan=False)
quats = st.tuples(*[st.floats(-1.0, 1.0, allow_nan=False)] * 4).filter(lambda q: np.linalg.norm(q) > 0.1)
translations = st.tuples(finite, finite, finite)


def _rigid(q, t) -> np.ndarray:
    return make_T(quat_to_R(np.array(q)), np.array(t))


# known answers ----------------------------------------------------------------------------------------------

def test_quarter_turn_about_z_then_shift():
    T = make_T(rot_z(math.pi / 2), [1.0, 2.0, 3.0])
    # x -> y, y -> -x, then + (1, 2, 3)
    got = transform_points(T, [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]])
    assert np.allclose(got, [[1.0, 3.0, 3.0], [0.0, 2.0, 3.0], [1.0, 2.0, 3.0]])
    assert np.allclose(invert_T(T), make_T(rot_z(-math.pi / 2), [-2.0, 1.0, -3.0]))


def test_elementary_rotations_turn_the_axes_the_right_hand_way():
    a = math.pi / 2
    assert np.allclose(rot_x(a) @ [0, 1, 0], [0, 0, 1])
    assert np.allclose(rot_y(a) @ [0, 0, 1], [1, 0, 0])
    assert np.allclose(rot_z(a) @ [1, 0, 0], [0, 1, 0])
    # yaw then pitch then roll: R = Rz Ry Rx (a pure yaw of 30 degrees is rot_z)
    assert np.allclose(euler_to_R(math.radians(30)), rot_z(math.radians(30)))
    assert np.allclose(euler_to_R(0.1, 0.2, 0.3), rot_z(0.1) @ rot_y(0.2) @ rot_x(0.3))


def test_quaternion_of_a_quarter_turn_about_z_is_w_first():
    s = math.sqrt(0.5)
    assert np.allclose(R_to_quat(rot_z(math.pi / 2)), [s, 0.0, 0.0, s])
    assert np.allclose(R_to_quat(np.eye(3)), [1.0, 0.0, 0.0, 0.0])
    # a half turn about x takes the branch where the trace is negative
    assert np.allclose(np.abs(R_to_quat(rot_x(math.pi))), [0.0, 1.0, 0.0, 0.0])
    assert np.allclose(quat_to_R([2.0, 0.0, 0.0, 0.0]), np.eye(3))  # normalised first


def test_rotation_angle_is_the_geodesic_distance():
    assert rotation_angle(rot_x(0.7), np.eye(3)) == pytest.approx(0.7)
    assert rotation_angle(rot_z(0.2), rot_z(-0.3)) == pytest.approx(0.5)
    assert rotation_angle(rot_y(math.pi), np.eye(3)) == pytest.approx(math.pi)


def test_pinhole_projection_known_pixel():
    uv, z = project_points([[0.5, -0.25, 2.0]], INTR)
    # u = 0.5 / 2 * 500 + 319.5, v = -0.25 / 2 * 510 + 239.5
    assert np.allclose(uv, [[444.5, 175.75]]) and np.allclose(z, [2.0])
    assert np.allclose(unproject_pixels([[319.5, 239.5]], [3.0], INTR), [[0.0, 0.0, 3.0]])
    assert np.allclose(unproject_pixels([[819.5, 749.5]], [1.0], INTR), [[1.0, 1.0, 1.0]])


def test_points_on_or_behind_the_camera_get_nan_pixels():
    uv, z = project_points([[0.1, 0.1, 0.0], [0.1, 0.1, -1.0], [0.0, 0.0, 1.0]], INTR)
    assert np.isnan(uv[:2]).all() and np.allclose(uv[2], [319.5, 239.5])
    assert np.allclose(z, [0.0, -1.0, 1.0])


def test_unproject_in_float32_for_display_clouds():
    p = unproject_pixels(np.array([[10, 20]]), np.array([1.5]), INTR, dtype=np.float32)
    assert p.dtype == np.float32 and np.allclose(p, [[(10 - 319.5) / 500 * 1.5, (20 - 239.5) / 510 * 1.5, 1.5]])


def test_every_pixel_of_an_image_unprojects_and_projects_back():
    """The vectorised round trip the lifting steps rely on: unproject_pixels then project, at random depths."""
    v, u = np.mgrid[0:INTR.height:7, 0:INTR.width:7]
    uv = np.stack([u.ravel(), v.ravel()], axis=1)
    z = np.random.default_rng(3).uniform(0.2, 9.0, len(uv))
    p = unproject_pixels(uv, z, INTR)
    assert p.shape == (len(uv), 3) and np.array_equal(p[:, 2], z)
    assert np.allclose(project(p, INTR), uv, atol=1e-9)


def test_project_with_min_depth_clamps_and_keeps_float32():
    """min_depth: points at or behind the camera get finite pixels as if at min_depth; float32 stays float32
    (the sightline sampler rounds float32 samples to depth-image cells)."""
    pts = np.array([[0.5, -0.25, 2.0], [0.001, 0.002, -1.0]], np.float32)
    uv = project(pts, INTR, min_depth=np.float32(1e-3))
    assert uv.dtype == np.float32 and np.isfinite(uv).all()
    assert np.allclose(uv, [[444.5, 175.75], [0.001 / 1e-3 * 500 + 319.5, 0.002 / 1e-3 * 510 + 239.5]], rtol=1e-6)


def test_look_at_points_x_forward_and_keeps_z_up():
    R = look_at_R([0.0, 2.0, 0.0])
    assert np.allclose(R, [[0, -1, 0], [1, 0, 0], [0, 0, 1]])  # x along +y, y (left) along -x, z up
    down = look_at_R([0.0, 0.0, -1.0])  # straight down: up is parallel, any left will do
    assert np.allclose(down[:, 0], [0, 0, -1]) and np.allclose(down.T @ down, np.eye(3))
    assert np.linalg.det(down) == pytest.approx(1.0)


def test_kabsch_recovers_a_known_motion():
    rng = np.random.default_rng(0)
    model = rng.normal(size=(6, 3))
    R, t = euler_to_R(0.4, -0.2, 0.9), np.array([0.3, -1.0, 2.0])
    R_fit, t_fit, rms = kabsch(model, model @ R.T + t)
    assert np.allclose(R_fit, R) and np.allclose(t_fit, t) and rms < 1e-9
    # a mirror image is not a rotation: the fit stays proper (det +1) and reports the misfit
    R_m, _, rms_m = kabsch(model, model * [1, 1, -1])
    assert np.linalg.det(R_m) == pytest.approx(1.0) and rms_m > 0.1


def test_kabsch_weights_follow_the_trusted_points():
    model = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
    observed = model + [0.5, 0.0, 0.0]
    observed[3] += [0.0, 0.0, 5.0]  # one outlier
    _, t, rms = kabsch(model, observed, weights=np.array([1.0, 1.0, 1.0, 1e-9]))
    assert np.allclose(t, [0.5, 0.0, 0.0], atol=1e-6) and rms < 1e-3


def test_world_camera_pose_fallback_order():
    f = Frame(np.zeros((4, 4, 3), np.uint8), np.ones((4, 4), np.float32), Intrinsics(4, 4, 2, 2, 1.5, 1.5), 0.0, 0)
    cfg_T = make_T(rot_z(0.5), [1, 2, 3])
    assert np.array_equal(world_camera_pose(f, None), np.eye(4))
    assert np.array_equal(world_camera_pose(f, None, default=2 * np.eye(4)), 2 * np.eye(4))
    assert np.allclose(world_camera_pose(f, cfg_T.ravel().tolist()), cfg_T)
    f.T_world_camera = make_T(np.eye(3), [9, 9, 9])
    assert np.allclose(world_camera_pose(f, cfg_T.ravel().tolist()), f.T_world_camera)  # the source's pose wins
    f.T_world_camera = None
    with pytest.raises(FrameError, match="16 numbers"):
        world_camera_pose(f, [1.0] * 9)


# round trips ------------------------------------------------------------------------------------------------

@PROPS
@given(quats, translations, st.lists(translations, min_size=1, max_size=8))
def test_transform_then_inverse_gives_the_points_back(q, t, pts):
    T = _rigid(q, t)
    P = np.array(pts)
    assert np.allclose(T @ invert_T(T), np.eye(4), atol=1e-9)
    assert np.allclose(transform_points(invert_T(T), transform_points(T, P)), P, atol=1e-9)
    # distances are kept: a rigid motion
    assert np.allclose(np.linalg.norm(transform_points(T, P) - T[:3, 3], axis=1), np.linalg.norm(P, axis=1), atol=1e-9)


@PROPS
@given(quats, translations, quats, translations)
def test_inverse_of_a_composition_is_the_reversed_inverses(q1, t1, q2, t2):
    A, B = _rigid(q1, t1), _rigid(q2, t2)
    assert np.allclose(invert_T(A @ B), invert_T(B) @ invert_T(A), atol=1e-9)


@PROPS
@given(st.floats(0.0, 639.0), st.floats(0.0, 479.0), st.floats(0.05, 20.0))
def test_unproject_then_project_gives_the_pixel_back(u, v, z):
    p = unproject_pixels([[u, v]], [z], INTR)
    assert p[0, 2] == pytest.approx(z)
    uv, zz = project_points(p, INTR)
    assert np.allclose(uv, [[u, v]], atol=1e-7) and np.allclose(zz, [z])


@PROPS
@given(quats)
def test_quaternion_round_trip(q):
    q = np.array(q) / np.linalg.norm(q)
    R = quat_to_R(q)
    assert np.allclose(R.T @ R, np.eye(3), atol=1e-12) and np.linalg.det(R) == pytest.approx(1.0)
    back = R_to_quat(R)
    # q and -q are one rotation: the result is the one with w >= 0 (either, when w is 0)
    assert back[0] >= 0 and (np.allclose(back, q, atol=1e-7) or np.allclose(back, -q, atol=1e-7))
    if abs(q[0]) > 1e-6:
        assert np.allclose(back, np.sign(q[0]) * q, atol=1e-7)
    assert np.allclose(quat_to_R(back), R, atol=1e-9)


@PROPS
@given(angles, st.floats(-1.5, 1.5), angles)
def test_euler_round_trip_away_from_gimbal_lock(yaw, pitch, roll):
    R = euler_to_R(yaw, pitch, roll)
    y, p, r = R_to_euler(R)
    assert np.allclose(euler_to_R(y, p, r), R, atol=1e-9)
    assert p == pytest.approx(pitch, abs=1e-9)


@PROPS
@given(st.tuples(finite, finite, finite).filter(lambda f: np.linalg.norm(f) > 1e-3))
def test_look_at_is_a_rotation_with_x_forward(forward):
    R = look_at_R(np.array(forward))
    f = np.array(forward) / np.linalg.norm(forward)
    assert np.allclose(R.T @ R, np.eye(3), atol=1e-9) and np.linalg.det(R) == pytest.approx(1.0)
    assert np.allclose(R[:, 0], f, atol=1e-9)
    assert R[2, 2] >= -1e-9  # z as close to world up as the forward axis allows
