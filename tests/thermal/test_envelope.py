"""hpt4m.thermal.envelope: the cylindrical gaze envelope's inside test and weight profiles, by known answers."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hpt4m.geometry import make_T, quat_to_R, transform_points
from hpt4m.thermal.envelope import envelope_weights, gaze_offsets

# a 1 m wide cylinder (R = 0.5) along +z from the origin, 5 m long; the rim heats at a fifth of the centre's rate
CYL = dict(diameter=1.0, max_range=5.0, rim_weight=0.2)
ORIGIN, AXIS = np.zeros(3), np.array([0.0, 0.0, 2.0])  # the direction need not be a unit vector


def weights(r, t=1.0, **kw):
    """Weights of points at distances r (list) from the centre line, t metres along it."""
    pts = np.array([[x, 0.0, t] for x in r])
    return envelope_weights(pts, ORIGIN, AXIS, **{**CYL, **kw})


def test_gaze_offsets_known_answer():
    t, r2 = gaze_offsets([[3.0, 4.0, 10.0], [0.0, 0.0, -2.0]], [0.0, 0.0, 0.0], [0.0, 0.0, 5.0])
    assert t.dtype == np.float32 and np.allclose(t, [10.0, -2.0]) and np.allclose(r2, [25.0, 0.0])
    t, r2 = gaze_offsets([[2.0, 2.0, 1.0]], [1.0, 1.0, 1.0], [1.0, 1.0, 0.0])  # a diagonal ray off the origin
    assert np.allclose(t, [math.sqrt(2)]) and np.allclose(r2, [0.0], atol=1e-6)


def test_linear_profile_falls_from_one_to_the_rim_weight():
    inside, w = weights([0.0, 0.25, 0.49, 0.51])
    assert inside.tolist() == [True, True, True, False]
    # rim + (1 - rim) * (1 - r / R)
    assert np.allclose(w, [1.0, 0.2 + 0.8 * 0.5, 0.2 + 0.8 * 0.02, 0.0], atol=1e-6)


def test_quadratic_profile():
    _, w = weights([0.25], falloff_power=2.0)
    assert np.allclose(w, [0.2 + 0.8 * 0.25])


def test_gaussian_profile_width_in_metres():
    _, w = weights([0.0, 0.1, 0.2], falloff="gaussian", falloff_width=0.1)
    assert np.allclose(w, [1.0, 0.2 + 0.8 * math.exp(-0.5), 0.2 + 0.8 * math.exp(-2.0)], atol=1e-6)


def test_flat_profile_heats_the_core_evenly():
    _, w = weights([0.0, 0.1, 0.2, 0.35], falloff="flat", falloff_core=0.2)
    # 1 within 0.2 m, then linear over the last 0.3 m: at 0.35 m, halfway
    assert np.allclose(w, [1.0, 1.0, 1.0, 0.2 + 0.8 * 0.5], atol=1e-6)
    _, whole = weights([0.3], falloff="flat", falloff_core=9.0)  # a core wider than the cylinder: the radius
    assert np.allclose(whole, [1.0])


def test_points_behind_the_head_or_past_the_range_are_outside():
    pts = np.array([[0, 0, -0.1], [0, 0, 0.0], [0, 0, 0.01], [0, 0, 5.0], [0, 0, 5.01]], float)
    inside, w = envelope_weights(pts, ORIGIN, AXIS, **CYL)
    assert inside.tolist() == [False, False, True, True, False] and np.array_equal(w == 0, ~inside)


def test_an_unknown_falloff_is_refused_by_name():
    with pytest.raises(ValueError, match="'cone'"):
        weights([0.0], falloff="cone")


def test_no_points_no_weights():
    inside, w = envelope_weights(np.zeros((0, 3)), ORIGIN, AXIS, **CYL)
    assert inside.shape == w.shape == (0,)


quats = st.tuples(*[st.floats(-1.0, 1.0, allow_nan=False)] * 4).filter(lambda q: np.linalg.norm(q) > 0.1)


@settings(max_examples=150, deadline=None)
@given(quats, st.tuples(*[st.floats(-3.0, 3.0)] * 3), st.floats(0.0, 0.6), st.floats(0.05, 6.0), st.floats(0, 2 * math.pi),
       st.sampled_from(["power", "gaussian", "flat"]))
def test_the_envelope_moves_with_the_head(q, t, r, along, phi, falloff):
    """The same point in the head's frame gets the same weight wherever the head is: only the offsets from the
    ray count. Inside: 0 < t <= range and r <= R; weights lie between the rim weight and 1."""
    T = make_T(quat_to_R(np.array(q)), np.array(t))
    local = np.array([[r * math.cos(phi), r * math.sin(phi), along]])
    kw = dict(CYL, falloff=falloff, falloff_core=0.1)
    inside0, w0 = envelope_weights(local, ORIGIN, AXIS, **kw)
    inside1, w1 = envelope_weights(transform_points(T, local), T[:3, 3], T[:3, :3] @ AXIS, **kw)
    # float32 r**2 = |p - o|**2 - t**2 cancels on the centre line: r is good to a few mm there (about 3 mm at 6 m)
    if abs(r - 0.5) > 0.01 and abs(along - 5.0) > 0.01:
        assert inside0[0] == inside1[0] == (r <= 0.5 and along <= 5.0)
        assert w1[0] == pytest.approx(w0[0], abs=0.01)
    if inside0[0]:
        assert 0.2 - 1e-6 <= w0[0] <= 1.0 + 1e-6
