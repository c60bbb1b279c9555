"""The simulator records the truly fixated surface point: where the true gaze ray first meets the static world."""

import numpy as np

from hpt4m.sim import Simulator, load_scene
from hpt4m.types import truth_from_dict, truth_to_dict


def test_gaze_point_lies_on_the_looked_at_ball_and_on_the_gaze_line():
    s = Simulator(load_scene("two-balls"), width=160, height=120)
    f = s.frame(60)  # 2 s: dwelling on the first target
    tr = f.truth
    assert tr.looking_at == "ball_left" and tr.gaze_object == "ball_left"
    ball = {o.name: o for o in tr.objects}["ball_left"]
    p = tr.gaze_point
    # on the ball's surface: no farther from its centre than its radius, on the head's side of it
    r = float(np.max(ball.size)) / 2
    assert np.linalg.norm(p - ball.position_camera) <= r + 1e-3
    assert np.linalg.norm(p - tr.gaze_origin) < np.linalg.norm(ball.position_camera - tr.gaze_origin)
    # on the gaze line
    d = p - tr.gaze_origin
    assert np.linalg.norm(d - (d @ tr.gaze_dir) * tr.gaze_dir) < 1e-4 and d @ tr.gaze_dir > 0


def test_gaze_point_survives_the_recording_round_trip():
    tr = Simulator(load_scene("two-balls"), width=160, height=120).frame(60).truth
    back = truth_from_dict(truth_to_dict(tr))
    np.testing.assert_allclose(back.gaze_point, tr.gaze_point)
    assert back.gaze_object == tr.gaze_object
    old = truth_to_dict(tr)
    del old["gaze_point"], old["gaze_object"]  # a recording made before the field existed
    assert truth_from_dict(old).gaze_point is None


def test_eyes_fixate_a_thin_object_whose_centre_the_head_ray_passes():
    # clustered: the head aims at the drill's bounding-box centre, which lies off its surface, so the ray meets the
    # table behind it; the fixated point is the drill's surface point nearest the ray, seen from the head
    s = Simulator(load_scene("clustered"), width=160, height=120)
    tr = s.frame(30).truth
    assert tr.looking_at == "drill" and tr.gaze_object == "drill"
    drill = {o.name: o for o in tr.objects}["drill"]
    assert np.linalg.norm(tr.gaze_point - drill.position_camera) <= np.linalg.norm(drill.size) / 2  # on the drill
    d = tr.gaze_point - tr.gaze_origin
    angle = np.degrees(np.arccos(d @ tr.gaze_dir / np.linalg.norm(d)))
    assert 0.5 < angle < 15.0  # off the head's line, within the eyes' reach
