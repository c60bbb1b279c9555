"""The One-Euro pose filter and ball lifting on hand-made inputs with known answers."""

from __future__ import annotations

import numpy as np

from hpt4m.geometry import euler_to_R, make_T, rotation_angle
from hpt4m.tracking.filter import PoseFilter
from hpt4m.tracking.lift import lift_ball
from hpt4m.types import Intrinsics


def test_filter_follows_a_steady_turn_without_lag_and_cuts_jitter():
    rng = np.random.default_rng(3)
    f = PoseFilter()
    raw_err, filt_err = [], []
    for k in range(120):
        t = k / 30.0
        R_true = euler_to_R(np.radians(40.0 * t))  # 40 °/s turn
        R_meas = R_true @ euler_to_R(*np.radians(rng.normal(scale=0.5, size=3)))
        T = f.update(make_T(R_meas, [0, 0, 2.0]), t)
        if k > 30:
            raw_err.append(np.degrees(rotation_angle(R_meas, R_true)))
            filt_err.append(np.degrees(rotation_angle(T[:3, :3], R_true)))
    assert np.mean(filt_err) < 0.8 * np.mean(raw_err)  # jitter cut
    assert np.mean(filt_err) < 0.6  # and no lag (40 °/s × one frame would be 1.3°)


def _sphere_depth(intr: Intrinsics, centre, radius):
    u, v = np.meshgrid(np.arange(intr.width), np.arange(intr.height))
    d = np.stack([(u - intr.cx) / intr.fx, (v - intr.cy) / intr.fy, np.ones_like(u, dtype=float)], -1)
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    b = d @ centre
    disc = b**2 - (centre @ centre - radius**2)
    s = b - np.sqrt(np.maximum(disc, 0))
    depth = np.where(disc > 0, s * d[..., 2], 3.0).astype(np.float32)
    return depth, disc > 0


def test_lift_recovers_ball_centre():
    intr = Intrinsics.from_fov(640, 480, 58.0)
    c = np.array([0.05, -0.03, 1.5])
    depth, ball = _sphere_depth(intr, c, 0.0335)
    u = intr.fx * c[0] / c[2] + intr.cx
    v = intr.fy * c[1] / c[2] + intr.cy
    r_px = intr.fx * 0.0335 / c[2]
    p, why = lift_ball(depth, intr, u, v, r_px, 0.0335)
    assert why == "" and np.linalg.norm(p - c) < 1e-3
    # with the colour mask, also from a circle centre that is 2 px off (a part-hidden ball)
    p, why = lift_ball(depth, intr, u + 2, v - 1, r_px, 0.0335, mask=(ball * 255).astype(np.uint8))
    assert why == "" and np.linalg.norm(p - c) < 2e-3


def test_lift_refuses_a_depth_hole():
    intr = Intrinsics.from_fov(160, 120, 58.0)
    c = np.array([0.0, 0.0, 1.5])
    depth, ball = _sphere_depth(intr, c, 0.0335)
    depth[ball] = 0.0
    p, why = lift_ball(depth, intr, intr.cx, intr.cy, intr.fx * 0.0335 / 1.5, 0.0335)
    assert p is None and "depth hole" in why
