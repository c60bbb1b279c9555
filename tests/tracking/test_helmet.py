"""The helmet tracker on simulator frames at known poses, and on bad input."""

from __future__ import annotations

import copy
import dataclasses

import cv2
import numpy as np
import pytest

from hpt4m.geometry import rotation_angle
from hpt4m.tracking import make_tracker
from hpt4m.types import Frame

from .conftest import ball_pixels


def _err_deg(res, frame) -> float:
    return float(np.degrees(rotation_angle(res.pose.T_camera_head[:3, :3], frame.truth.T_camera_head[:3, :3])))


def _with(frame: Frame, color=None, depth=None) -> Frame:
    return dataclasses.replace(frame, color=frame.color if color is None else color, depth=frame.depth if depth is None else depth)


def test_sweep_frames_track_within_a_degree(sweep_frames, tracker_cfg):
    tr = make_tracker(tracker_cfg)
    errs = []
    for f in sweep_frames:
        r = tr.update(f)
        assert r.pose is not None, r.reason
        errs.append(_err_deg(r, f))
        assert np.linalg.norm(r.pose.position - f.truth.gaze_origin) < 0.01
    assert np.mean(errs) < 1.0 and max(errs) < 2.5
    assert r.pose.support >= 3 and 0.0 < r.pose.confidence <= 1.0
    assert "face" in r.detail.labels


def test_tracks_round_to_the_back_of_the_head(turn_frames, tracker_cfg):
    tr = make_tracker(tracker_cfg)
    used = []
    for f in turn_frames:
        r = tr.update(f)
        assert r.pose is not None, r.reason
        assert _err_deg(r, f) < 3.0
        used.append(r.pose.support)
    assert min(used) == 3  # from behind only three balls show, and it still tracks


def test_back_of_head_without_history_gives_the_true_pose(turn_frames, tracker_cfg):
    """Acquiring from behind: the yellow balls are 90° symmetric, but every turned pose would show
    the blue ball (in front, or in profile), and the frame shows none there."""
    tr = make_tracker(tracker_cfg)
    r = tr.update(turn_frames[-1])
    assert r.pose is not None, r.reason
    assert _err_deg(r, turn_frames[-1]) <= 5.0


def test_facing_away_cold_start_gives_the_true_pose(away_frames, tracker_cfg):
    """two-balls and bench: the subject faces away the whole time, head bent down to the bench."""
    for f in away_frames:
        r = make_tracker(tracker_cfg).update(f)
        assert r.pose is not None, r.reason
        assert _err_deg(r, f) <= 5.0


def _hide_blue_of_turned_pose(frame, cfg, turn_deg: float):
    """The frame with a near grey occluder where the blue ball would be were the head turned by turn_deg."""
    from hpt4m.geometry import project_points, rot_z, transform_points

    T = frame.truth.T_camera_head.copy()
    T[:3, :3] = T[:3, :3] @ rot_z(np.radians(turn_deg))
    helmet = cfg.helmet
    face = [i for i, b in enumerate(helmet.balls) if b.color == "blue"]
    c = transform_points(T, np.array([helmet.balls[i].position for i in face]))
    uv, z = project_points(c, frame.intrinsics)
    col, dep = frame.color.copy(), frame.depth.copy()
    for (u, v), zz in zip(uv, z):
        r = int(2.0 * frame.intrinsics.fx * helmet.ball_radius / zz)
        cv2.circle(col, (int(u), int(v)), r, (110, 110, 110), -1)
        cv2.circle(dep, (int(u), int(v)), r, float(zz - 0.3), -1)
    return _with(frame, color=col, depth=dep)


def test_back_of_head_with_the_front_hypothesis_unverifiable_gives_no_pose(turn_frames, tracker_cfg):
    """Something in front of where the blue ball of the facing-the-camera pose would show: there is
    no negative evidence against that pose, front and back stay ambiguous, and there is no pose."""
    f = _hide_blue_of_turned_pose(turn_frames[-1], tracker_cfg, 180.0)
    r = make_tracker(tracker_cfg).update(f)
    assert r.pose is None and "ambiguous" in r.reason


def test_back_of_head_without_negative_evidence_gives_no_pose(turn_frames, tracker_cfg):
    cfg = copy.deepcopy(tracker_cfg)
    cfg.helmet.negative_evidence = False
    r = make_tracker(cfg).update(turn_frames[-1])
    assert r.pose is None and "ambiguous" in r.reason


@pytest.mark.parametrize("kind", ["black", "white", "no_helmet"])
def test_empty_frames_give_no_pose_and_tracking_recovers(sweep_frames, tracker_cfg, kind):
    f = sweep_frames[0]
    if kind == "black":
        bad = _with(f, color=np.zeros_like(f.color), depth=np.zeros_like(f.depth))
    elif kind == "white":
        bad = _with(f, color=np.full_like(f.color, 255))
    else:  # the background alone: paint everything orange-ish away
        hsv = cv2.cvtColor(f.color, cv2.COLOR_RGB2HSV)
        c = f.color.copy()
        c[(hsv[..., 1] > 60)] = (128, 128, 128)
        bad = _with(f, color=c)
    tr = make_tracker(tracker_cfg)
    assert tr.update(f).pose is not None
    r = tr.update(dataclasses.replace(bad, timestamp=f.timestamp + 1 / 30))
    assert r.pose is None and r.reason
    f2 = sweep_frames[2]
    r = tr.update(f2)
    assert r.pose is not None and _err_deg(r, f2) < 2.0


def test_one_ball_gives_no_pose(sweep_frames, tracker_cfg):
    f = sweep_frames[0]
    uv, rad = ball_pixels(f, tracker_cfg)
    c = f.color.copy()
    for i in range(1, len(uv)):  # paint over all but the first ball with helmet orange
        cv2.circle(c, (int(uv[i, 0]), int(uv[i, 1])), int(rad[i] * 1.4) + 2, (255, 120, 0), -1)
    r = make_tracker(tracker_cfg).update(_with(f, color=c))
    assert r.pose is None and "ball" in r.reason


def test_depth_holes_on_the_balls_give_no_pose(sweep_frames, tracker_cfg):
    f = sweep_frames[0]
    uv, rad = ball_pixels(f, tracker_cfg)
    d = f.depth.copy()
    for (u, v), r in zip(uv, rad):
        cv2.circle(d, (int(u), int(v)), int(r * 1.3) + 2, 0.0, -1)
    r = make_tracker(tracker_cfg).update(_with(f, depth=d))
    assert r.pose is None and "depth hole" in r.reason


def test_two_orange_things_still_give_the_helmet(sweep_frames, tracker_cfg):
    """A second orange object of helmet size elsewhere: the pose is the true one, never the other, and never none."""
    f = sweep_frames[0]
    c, d = f.color.copy(), f.depth.copy()
    h, w = f.shape
    box = (40, h - 140, 130, h - 60)  # ~0.3 m at 2 m, with depth, lower left
    c[box[1] : box[3], box[0] : box[2]] = (250, 115, 5)
    d[box[1] : box[3], box[0] : box[2]] = 2.0
    cv2.circle(c, (85, h - 100), 9, (215, 230, 40), -1)  # with a yellow ball on it
    tr = make_tracker(tracker_cfg)
    r = tr.update(_with(f, color=c, depth=d))
    assert r.pose is not None, r.reason  # the helmet is in full view: the decoy must not make it give up
    assert _err_deg(r, f) < 2.0


def test_iris_ranges_follow_exposure(sweep_frames, tracker_cfg):
    """A darker, then brighter exposure: the learned ranges keep the balls found."""
    tr = make_tracker(tracker_cfg)
    ok = 0
    for k, f in enumerate(sweep_frames[:16]):
        g = 1.0 + 0.06 * k  # exposure gain rising to ~1.9: the helmet drifts towards yellow
        c = np.clip(f.color.astype(np.float32) * g, 0, 255).astype(np.uint8)
        r = tr.update(_with(f, color=c))
        ok += r.pose is not None and _err_deg(r, f) < 2.5
    assert ok >= 15
    assert tr.iris.learned
