"""Each step of the face tracker on its own: detector boxes and landmarks on the real portraits, lifting,
the rigid fit on exact synthetic landmarks (a known answer), and the depth-only ICP on a head model."""

from __future__ import annotations

import numpy as np
import pytest

from hpt4m.geometry import euler_to_R, make_T, rotation_angle, transform_points
from hpt4m.tracking.face.detector import FaceDetector, decode_boxes, make_anchors, weighted_nms
from hpt4m.tracking.face.fit import color_fit, depth_fit, flatness, head_pose, umeyama, vertical_turn
from hpt4m.tracking.face.headmodel import HeadModel, head_points
from hpt4m.tracking.face.landmarks import LandmarkModel, roi_from_detection, roi_from_landmarks
from hpt4m.tracking.face.lift import lift_landmarks
from hpt4m.tracking.face.models import canonical_face
from hpt4m.types import Intrinsics

from .conftest import frontal_R
from .facerender import pose


def test_decoding_puts_a_box_on_its_anchor():
    anchors = make_anchors([(16, 2), (8, 6)])
    raw = np.zeros((len(anchors), 16), np.float32)
    logits = np.full(len(anchors), -50.0, np.float32)
    k = 300
    raw[k, 2:4] = [32, 16]  # 32 x 16 input pixels, centred on anchor k
    raw[k, 4:6] = [-8, 0]  # right eye 8 px left of the anchor centre
    logits[k] = 200.0  # clipped to 100: no overflow
    boxes, scores = decode_boxes(raw, logits, anchors, 128, 0.5)
    assert len(boxes) == 1 and scores[0] == pytest.approx(1.0)
    cx, cy = anchors[k]
    np.testing.assert_allclose(boxes[0, :4], [cx - 0.125, cy - 1 / 16, cx + 0.125, cy + 1 / 16])
    np.testing.assert_allclose(boxes[0, 4:6], [cx - 8 / 128, cy])


def test_weighted_nms_merges_overlaps_by_score():
    b = np.array([[0, 0, 10, 10], [1, 0, 11, 10], [50, 50, 60, 60]], float)
    out = weighted_nms(b, np.array([0.9, 0.3, 0.8]))
    assert len(out) == 2
    np.testing.assert_allclose(out[0][0], [0.25, 0, 10.25, 10])  # (0.9 * 0 + 0.3 * 1) / 1.2
    assert out[0][1] == 0.9


@pytest.mark.parametrize("kind", ["full", "short"])
@pytest.mark.parametrize("name", ["obama", "biden"])
def test_detector_finds_the_portrait_face(request, kind, name):
    rgb = request.getfixturevalue(name)
    faces = FaceDetector(kind).detect(rgb)
    assert len(faces) == 1
    f = faces[0]
    (u0, v0, u1, v1), kp = f.box, f.keypoints
    assert 0.2 < (u1 - u0) / rgb.shape[1] < 0.45  # a head-and-shoulders portrait
    assert v1 < 0.5 * rgb.shape[0]  # the face is in the upper half
    assert np.all((kp[:4, 0] > u0) & (kp[:4, 0] < u1) & (kp[:4, 1] > v0) & (kp[:4, 1] < v1))
    right_eye, left_eye, nose, mouth = kp[:4]
    assert right_eye[0] < nose[0] < left_eye[0]  # facing the camera: his right eye on the image's left
    assert max(right_eye[1], left_eye[1]) < nose[1] < mouth[1]


def test_landmarks_lie_on_the_face(obama):
    face = FaceDetector("full").detect(obama)[0]
    lm_model = LandmarkModel()
    lm = lm_model.run(obama, roi_from_detection(face))
    again = lm_model.run(obama, roi_from_landmarks(lm.uv))
    assert lm.presence > 0.9
    (u0, v0, u1, v1) = face.box
    pad = 0.15 * (u1 - u0)
    inside = (again.uv[:, 0] > u0 - pad) & (again.uv[:, 0] < u1 + pad) & (again.uv[:, 1] > v0 - pad) & (again.uv[:, 1] < v1 + pad)
    assert inside.mean() > 0.98
    # the landmarks' eyes and nose tip sit on the detector's
    np.testing.assert_allclose(again.uv[1], face.keypoints[2], atol=0.08 * (u1 - u0))
    right_eye = (again.uv[33] + again.uv[133]) / 2  # the subject's right eye: between its two corners
    np.testing.assert_allclose(right_eye, face.keypoints[0], atol=0.08 * (u1 - u0))
    # tracking the ROI from the landmarks is stable
    assert np.abs(again.uv - lm.uv).mean() < 0.01 * (u1 - u0)


def test_lift_rejects_holes_and_edges():
    intr = Intrinsics.from_fov(64, 48, 60.0)
    depth = np.full((48, 64), 1.0, np.float32)
    depth[:, 32:] = 2.0  # an edge at column 32
    depth[5:15, 5:15] = 0.0  # a hole
    uv = np.array([[20.0, 30.0], [10.0, 10.0], [32.0, 30.0], [50.0, 30.0]])
    lifted = lift_landmarks(uv, depth, intr)
    assert lifted.ok.tolist() == [True, False, False, True]
    assert lifted.points[0, 2] == pytest.approx(1.0) and lifted.points[3, 2] == pytest.approx(2.0)
    assert np.isnan(lifted.points[1]).all()


def _exact_view(T_camera_head, scale=1.07):
    """Exact camera-frame landmarks of a face `scale` times the canonical one at pose T_camera_head."""
    face = canonical_face()
    centre = np.array([0.0, 0.020, -0.030])
    from hpt4m.tracking.face.fit import R_FACE_HEAD

    T_head_face = make_T(R_FACE_HEAD.T, -R_FACE_HEAD.T @ (scale * centre))
    pts = transform_points(T_camera_head @ T_head_face, face.vertices * scale)
    return face, pts, centre


def test_rigid_fit_recovers_an_exact_pose():
    T = pose(yaw_deg=35.0, pitch_deg=-12.0, roll_deg=5.0, distance=0.9)
    face, pts, centre = _exact_view(T)
    s, _, _ = umeyama(face.vertices, pts)
    assert s == pytest.approx(1.07)
    fit = depth_fit(pts, np.ones(468, bool), np.ones(468), face, 1.07)
    T_fit = head_pose(fit.R, fit.t, 1.07, centre)
    np.testing.assert_allclose(T_fit, T, atol=1e-9)
    assert fit.rms < 1e-9 and fit.inliers.all()


def test_rigid_fit_drops_outliers():
    T = pose(yaw_deg=-50.0, distance=1.2)
    face, pts, centre = _exact_view(T)
    rng = np.random.default_rng(3)
    bad = rng.choice(468, 60, replace=False)
    pts = pts.copy()
    pts[bad] += rng.normal(0, 0.05, (60, 3))  # 13% of the landmarks 5 cm off (background, hair)
    fit = depth_fit(pts, np.ones(468, bool), np.ones(468), face, 1.07)
    assert np.degrees(rotation_angle(head_pose(fit.R, fit.t, 1.07, centre)[:3, :3], T[:3, :3])) < 0.5
    assert not fit.inliers[bad].any() or fit.inliers[bad].mean() < 0.1


def test_color_fit_on_exact_projection_is_near_the_truth():
    intr = Intrinsics.from_fov(640, 480, 60.0)
    T = pose(yaw_deg=20.0, pitch_deg=10.0, distance=0.8)
    face, pts, centre = _exact_view(T, scale=1.0)
    uv = np.stack([pts[:, 0] / pts[:, 2] * intr.fx + intr.cx, pts[:, 1] / pts[:, 2] * intr.fy + intr.cy], 1)
    z_px = (pts[:, 2] - pts[:, 2].mean()) * intr.fx / pts[:, 2].mean()
    R, t, d = color_fit(uv, z_px, intr, face, 1.0)  # no depth: distance from the face's size
    assert d == pytest.approx(0.8, abs=0.08)
    assert np.degrees(rotation_angle(head_pose(R, t, 1.0, centre)[:3, :3], T[:3, :3])) < 3.0


def test_flatness_tells_a_photo_from_a_face():
    face = canonical_face()
    assert flatness(face.vertices) > 0.01
    flat = face.vertices.copy()
    flat[:, 2] = 0.001 * np.sin(flat[:, 0] * 50)
    assert flatness(flat) < 0.002


def test_icp_on_the_head_model_follows_a_turn(face_scene):
    """Model from views at -40..40° yaw; ICP from 10° off recovers a view 70° round (the face half out of sight)."""
    model = HeadModel(voxel=0.008, max_points=4000)
    for yaw in (-40, -20, 0, 20, 40):
        T = pose(yaw, distance=1.0)
        model.add(head_points(face_scene.render(T), T, 0.15, (0.3, 0.4)), T)
    T_true = pose(70.0, distance=1.0)
    frame = face_scene.render(T_true)
    T_init = pose(60.0, distance=1.0)
    pts = head_points(frame, T_init, 0.15, (0.3, 0.4))
    r = model.register(pts, T_init, 0.02, 30)
    assert r.fitness > 0.6
    assert np.degrees(rotation_angle(r.T_camera_head[:3, :3], T_true[:3, :3])) < 3.0
    assert np.linalg.norm(r.T_camera_head[:3, 3] - T_true[:3, 3]) < 0.01


def test_vertical_turn_keeps_the_face_pitch_and_roll():
    """The refinement of a turned face takes ICP's turn about the head's vertical axis and nothing else."""
    T_face = make_T(frontal_R() @ euler_to_R(np.radians(40), np.radians(12), np.radians(-3)), [0.05, 0.0, 1.1])
    T_icp = make_T(T_face[:3, :3] @ euler_to_R(np.radians(9), np.radians(5), np.radians(4)), [0.06, 0.01, 1.12])
    T = vertical_turn(T_face, T_icp)
    want = T_face[:3, :3] @ euler_to_R(np.radians(9))
    assert np.degrees(rotation_angle(T[:3, :3], want)) < 1e-6
    np.testing.assert_allclose(T[:3, 3], T_icp[:3, 3])


def test_head_model_normals_are_estimated_only_when_points_join(face_scene):
    """ICP's target (the model with normals) is rebuilt when new surface joins, not when a view adds nothing."""
    model = HeadModel(voxel=0.008, max_points=4000)
    T = pose(0.0, distance=1.0)
    pts = head_points(face_scene.render(T), T, 0.15)
    model.add(pts, T)
    first = model.cloud()
    assert len(first.normals) == len(model) > 300
    model.add(pts, T)  # the same view again: no new voxel
    assert model.cloud() is first
    T2 = pose(40.0, distance=1.0)
    model.add(head_points(face_scene.render(T2), T2, 0.15), T2)  # the side of the head: new points
    rebuilt = model.cloud()
    assert rebuilt is not first and len(rebuilt.normals) == len(model) > len(first.points)
    n = np.asarray(rebuilt.normals)
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-6)


def test_frontal_helper_is_the_frontal_pose():
    np.testing.assert_allclose(pose()[:3, :3], frontal_R())
    assert np.allclose(euler_to_R(0.0), np.eye(3))


def _trimmed_fit_every_round(points, usable, weights, face, scale, rounds, floor=0.01, min_points=12):
    """depth_fit's trimmed Kabsch written out with every round run (no early stop): the known answer."""
    from hpt4m.geometry import kabsch

    keep, model = usable.copy(), face.vertices * scale
    for _ in range(rounds):
        R, t, _ = kabsch(model[keep], points[keep], weights[keep])
        res = np.full(len(points), np.inf)
        res[usable] = np.linalg.norm(points[usable] - (model[usable] @ R.T + t), axis=1)
        new = usable & (res <= max(floor, float(np.median(res[keep]))))
        if new.sum() < min_points:
            break
        keep = new
    R, t, rms = kabsch(model[keep], points[keep], weights[keep])
    return R, t, rms, keep


@pytest.mark.parametrize("rounds", [0, 1, 4, 12])
def test_depth_fit_stopping_early_gives_every_rounds_answer(rounds):
    """depth_fit stops once a round keeps the same inliers (every later round would repeat it): the same pose,
    residual and inliers, bit for bit, as running all the rounds."""
    T = pose(yaw_deg=-30.0, pitch_deg=8.0, distance=1.1)
    face, pts, _ = _exact_view(T)
    rng = np.random.default_rng(5)
    pts = pts + rng.normal(0, 0.002, pts.shape)  # depth noise: the inliers settle after a round or two
    bad = rng.choice(468, 50, replace=False)
    pts[bad] += rng.normal(0, 0.04, (50, 3))
    usable, w = np.ones(468, bool), rng.uniform(0.5, 2.0, 468)
    fit = depth_fit(pts, usable, w, face, 1.07, rounds=rounds)
    R, t, rms, keep = _trimmed_fit_every_round(pts, usable, w, face, 1.07, rounds)
    assert np.array_equal(fit.R, R) and np.array_equal(fit.t, t) and fit.rms == rms
    assert np.array_equal(fit.inliers, keep)
    if rounds >= 4:
        assert not fit.inliers[bad].all()  # the trimming did drop outliers


def test_head_model_cloud_lags_by_its_refresh_share(face_scene):
    """refresh_share (several people: tracker.face.people_model_refresh): ICP's target is rebuilt only once the points
    that joined exceed that share of it; until then ICP registers to the model as it was (0: at every join)."""
    model = HeadModel(voxel=0.008, max_points=4000)
    T = pose(0.0, distance=1.0)
    model.add(head_points(face_scene.render(T), T, 0.15), T)
    first = model.cloud()
    built = len(model)
    T2 = pose(25.0, distance=1.0)
    model.add(head_points(face_scene.render(T2), T2, 0.15), T2)
    joined = len(model) - built
    assert 0 < joined
    model.refresh_share = (joined + 1) / built  # just more than what joined: the old cloud stays
    assert model.cloud() is first and len(first.points) == built
    model.refresh_share = (joined - 1) / built  # just less: rebuilt with every point
    rebuilt = model.cloud()
    assert rebuilt is not first and len(rebuilt.points) == len(model) == built + joined
    model.refresh_share = 0.0
    assert model.cloud() is rebuilt  # nothing joined since
