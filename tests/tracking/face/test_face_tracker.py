"""The face tracker as a whole: real portraits, textured renders at known poses, the depth-only continuation
through a full turn, and bad input (no face, two faces, no depth, a flat photo, unregistered depth)."""

from __future__ import annotations

import numpy as np
import pytest

from hpt4m.config import load_config
from hpt4m.errors import ConfigError
from hpt4m.geometry import rotation_angle
from hpt4m.types import Frame, Intrinsics

from .conftest import frontal_R, make_face_tracker
from .facerender import pose


def _photo_frame(rgb, depth=None, registered=True):
    h, w = rgb.shape[:2]
    d = np.zeros((h, w), np.float32) if depth is None else depth
    return Frame(color=rgb, depth=d, intrinsics=Intrinsics.from_fov(w, h, 50.0), timestamp=0.0, index=0, registered=registered)


def _err(res, T):
    return np.degrees(rotation_angle(res.pose.T_camera_head[:3, :3], T[:3, :3]))


def test_frontal_portrait_is_frontal(face_tracker, obama):
    res = face_tracker.update(_photo_frame(obama))
    assert res.pose is not None and res.detail.state == "face"
    assert "colour-only" in res.detail.note  # a photo has no depth
    assert np.degrees(rotation_angle(res.pose.T_camera_head[:3, :3], frontal_R())) < 10.0
    assert res.pose.confidence == pytest.approx(0.3)


def test_partial_face_gives_a_sane_pose_or_no_face(face_tracker):
    from .facerender import portrait

    res = face_tracker.update(_photo_frame(portrait("obama_partial_face")))
    # the same frontal portrait, cut at the face's middle: the landmarks still find it, a colour-only pose (no depth
    # in a photo), frontal, not a wild pose
    assert res.pose is not None, res.reason
    assert res.detail.state == "face" and "colour-only" in res.detail.note
    assert res.pose.confidence == pytest.approx(0.3)
    assert np.degrees(rotation_angle(res.pose.T_camera_head[:3, :3], frontal_R())) < 10.0


@pytest.mark.parametrize("yaw,pitch", [(0, 0), (30, 10), (-25, -10), (0, 25)])
def test_rendered_face_pose(face_scene, yaw, pitch):
    T = pose(yaw, pitch, distance=0.9)
    res = make_face_tracker().update(face_scene.render(T))
    assert res.pose is not None and res.detail.state == "face", res.reason
    assert _err(res, T) < 6.0
    assert np.linalg.norm(res.pose.T_camera_head[:3, 3] - T[:3, 3]) < 0.02
    assert len(res.detail.landmarks_px) == 468 and res.detail.fit_rms_mm < 8


@pytest.mark.parametrize("scale", [0.9, 1.15])
def test_the_subject_scale_is_measured(obama, scale):
    """A head 0.9 or 1.15 times the canonical face's size: the depth fits measure it (and so place the head centre,
    which lies behind the face by the scaled offset); a tracker that kept the canonical size would read 1.0."""
    from .facerender import FaceScene, portrait_landmarks

    scene = FaceScene(obama, portrait_landmarks(obama), scale=scale)
    tracker = make_face_tracker()
    for i in range(12):
        T = pose(5.0 * np.sin(i / 3), 0, 0.9)
        res = tracker.update(scene.render(T, t=i / 30, index=i))
        assert res.pose is not None and res.detail.state == "face", res.reason
    assert tracker.scale == pytest.approx(scale, abs=0.02)
    assert np.linalg.norm(res.pose.T_camera_head[:3, 3] - T[:3, 3]) < 0.01


def test_a_cold_start_on_a_profile_gives_no_pose(face_scene):
    res = make_face_tracker().update(face_scene.render(pose(75, 0, 0.9)))
    assert res.pose is None and "face turned" in res.reason and res.detail.state == "lost"


def test_depth_only_carries_a_full_turn(face_scene):
    """Turn 360° (9° a frame at 30 fps): the face while it is in view, depth-only round the back, no flip.
    This render's head is a smooth ellipsoid that turns with its shoulders, so the body cue is what holds the yaw."""
    tracker = make_face_tracker(body_cue=True, reacquire_max_deg=20.0)
    states, errors, back = [], [], None
    for i in range(41):
        T = pose(9.0 * i, distance=1.1)
        res = tracker.update(face_scene.render(T, t=i / 30, index=i))
        states.append(res.detail.state)
        errors.append(_err(res, T) if res.pose is not None else np.nan)
        back = res if i == 20 else back
    errors = np.array(errors)
    assert states[0] == "face" and states[-1] == "face"
    assert states[20] == "depth-only"  # the back of the head
    # with the face turned far away by the depth pose, neither the detector nor the landmark model runs
    assert "detector" not in back.timings_ms and "landmarks" not in back.timings_ms
    assert "away (depth pose)" in back.detail.note
    assert np.isfinite(errors).all() and errors.max() < 10.0 and np.median(errors) < 5.0
    assert res.detail.model_points > 500


def test_no_face_in_view(face_tracker):
    rng = np.random.default_rng(0)
    img = rng.integers(0, 255, (480, 640, 3), dtype=np.uint8)
    res = face_tracker.update(_photo_frame(img, np.ones((480, 640), np.float32)))
    assert res.pose is None and res.reason == "no face in view" and res.detail.state == "lost"


def test_two_faces_take_the_nearest(face_tracker, obama):
    h = obama.shape[0]
    img = np.concatenate([obama, obama[:, ::-1]], axis=1)
    depth = np.zeros(img.shape[:2], np.float32)
    depth[:, obama.shape[1]:] = 1.5  # the right-hand face is nearer (depth only gives distance here)
    depth[:, :obama.shape[1]] = 3.0
    res = face_tracker.update(_photo_frame(np.ascontiguousarray(img), depth))
    assert res.detail.faces_found == 2 and "nearest the camera" in res.detail.note
    assert res.detail.landmarks_px[:, 0].min() > obama.shape[1]
    assert 0 <= res.detail.landmarks_px[:, 1].min() and res.detail.landmarks_px[:, 1].max() < h  # on the portrait
    # both are photos on flat depth: the nearer face is taken, and refused as a flat face (no pose)
    assert res.pose is None and "flat face" in res.reason


def test_flat_photo_is_not_a_head(face_scene):
    """The textured face pasted on a flat board 0.9 m away: the depth is a plane, so no pose."""
    frame = face_scene.render(pose(0, 0, 0.9))
    board = np.full_like(frame.depth, 0.9)
    flat = Frame(color=frame.color, depth=board, intrinsics=frame.intrinsics, timestamp=0.0, index=0)
    res = make_face_tracker().update(flat)
    assert res.pose is None and "flat face" in res.reason


def test_no_depth_on_the_face(face_scene):
    frame = face_scene.render(pose(20, 0, 0.9))
    holes = Frame(color=frame.color, depth=np.zeros_like(frame.depth), intrinsics=frame.intrinsics, timestamp=0.0, index=0)
    res = make_face_tracker().update(holes)
    assert res.pose is not None and res.pose.confidence == pytest.approx(0.3) and "no depth on the face" in res.detail.note
    assert _err(res, pose(20, 0, 0.9)) < 10.0
    res = make_face_tracker(color_only=False).update(holes)
    assert res.pose is None and res.reason == "no depth on the face"


def test_unregistered_depth_is_not_used(face_scene):
    frame = face_scene.render(pose(0, 0, 0.9))
    frame.registered = False
    res = make_face_tracker().update(frame)
    assert "depth not registered to colour" in res.detail.note and res.pose.confidence == pytest.approx(0.3)
    res = make_face_tracker(color_only=False).update(frame)
    assert res.pose is None and res.reason == "depth not registered to colour"


def test_detail_draws_and_describes(face_tracker, face_scene):
    frame = face_scene.render(pose(0, 0, 0.9))
    res = face_tracker.update(frame)
    out = res.detail.draw(frame.color)
    assert out.shape == frame.color.shape and out is not frame.color
    u, v = np.rint(res.detail.landmarks_px[1]).astype(int)
    assert tuple(out[v, u]) == (60, 220, 60)  # a landmark in the "face" colour
    lines = res.detail.status_lines()
    assert lines[0].startswith("face tracker: face")


def test_bad_face_settings_are_refused(tmp_path):
    p = tmp_path / "c.yaml"
    p.write_text("tracker:\n  kind: face\n  face:\n    detector: far\n")
    with pytest.raises(ConfigError, match="detector"):
        load_config(p)


def test_face_poster_scene_takes_the_real_head():
    """Simulator: the subject 1.2 m away and a face poster on the wall behind: the nearer, real head is tracked."""
    from hpt4m.sources import open_source

    src = open_source("synthetic:face-poster")
    frame = src.read()
    src.close()
    res = make_face_tracker().update(frame)
    assert res.detail.faces_found == 2 and "nearest the camera" in res.detail.note
    assert _err(res, frame.truth.T_camera_head) < 5.0
    assert np.linalg.norm(res.pose.T_camera_head[:3, 3] - frame.truth.T_camera_head[:3, 3]) < 0.02
