"""Rendered geometry agrees with the simulator's ground truth."""

import numpy as np
import pytest

from hpt4m.config import DEFAULT_HELMET_BALLS
from hpt4m.geometry import project_points, transform_points, unproject_pixels
from hpt4m.sim import Simulator, load_scene, render_object_crop
from hpt4m.sim.scene import OBJECT_CLASSES
from tests.helpers import NO_NOISE



def sim(name, sensor=None, w=320, h=240):
    return Simulator(load_scene(name, overrides={"sensor": sensor} if sensor else None), width=w, height=h)


def test_ball_depth_matches_known_distance():
    s = sim("yaw-sweep")  # full sensor noise
    f = s.frame(0)
    r = s.scene.subject.ball_radius
    centres = transform_points(f.truth.T_camera_head, [b["position"] for b in DEFAULT_HELMET_BALLS])
    uv, _ = project_points(centres, f.intrinsics)
    matched = 0
    for c, (u, v) in zip(centres, uv):
        d = f.depth[int(round(v)), int(round(u))]
        ray = c / np.linalg.norm(c)
        expected = (np.linalg.norm(c) - r) * ray[2]  # front surface of the ball on its centre ray
        sigma = 0.0015 * expected**2
        if abs(d - expected) < 4 * sigma + 0.003:
            matched += 1
    assert matched >= 3  # facing away and sideways: at least three balls in clear view


def test_back_projected_points_land_on_their_object():
    s = sim("clustered", NO_NOISE)
    f = s.frame(0)
    out = s.view.render(s.trajectory.state(0.0), s.world.lamp_states(0.0))
    for i, o in enumerate(f.truth.objects):
        vs, us = np.nonzero((out.owner == i) & (f.depth > 0))
        assert len(us) > 20, o.name
        pts = unproject_pixels(np.stack([us, vs], 1), f.depth[vs, us], f.intrinsics)
        dist = np.linalg.norm(pts - o.position_camera, axis=1)
        assert dist.max() < np.linalg.norm(o.size) / 2 + 0.01, o.name


def test_blue_ball_on_face_side():
    blue = [b for b in DEFAULT_HELMET_BALLS if b["color"] == "blue"]
    assert len(blue) == 1 and blue[0]["position"][0] > 0.05  # in front of the head centre, along the gaze
    # clustered: the subject faces the camera, so the blue ball shows; yaw-sweep faces away ... still sideways
    s = sim("clustered", NO_NOISE)
    f = s.frame(0)
    c = f.color.astype(int)
    blue_px = (c[..., 2] > 150) & (c[..., 0] < 90) & (c[..., 1] < 140)
    assert blue_px.sum() > 20
    vs, us = np.nonzero(blue_px)
    centre = transform_points(f.truth.T_camera_head, [blue[0]["position"]])
    uv, _ = project_points(centre, f.intrinsics)
    assert np.hypot(us.mean() - uv[0, 0], vs.mean() - uv[0, 1]) < 4
    assert f.truth.gaze_dir[2] < 0  # facing the camera


@pytest.mark.parametrize("name, hidden", [("bench", "hidden_cup"), ("search-room", "bottle_hidden")])
def test_hidden_object_invisible_from_head_visible_from_camera(name, hidden):
    s = sim(name, {"iris": {"enabled": False}}, 160, 120)
    for i in range(0, s.frame_count, s.frame_count // 12):
        o = {o.name: o for o in s.frame(i).truth.objects}[hidden]
        assert not o.visible_from_head, i
        assert o.visible_from_camera, i


def test_look_points_gaze_at_target():
    s = sim("two-balls", None, 160, 120)
    f = s.frame(60)  # 2 s: dwelling on the first target
    assert f.truth.looking_at == "ball_left"
    o = {o.name: o for o in f.truth.objects}["ball_left"]
    d = o.position_camera - f.truth.gaze_origin
    angle = np.degrees(np.arccos(np.dot(d / np.linalg.norm(d), f.truth.gaze_dir)))
    assert angle < 2.5  # wobble only
    assert s.frame(int(4.6 * 30)).truth.looking_at is None  # turning to the other ball


def test_misregistration_shifts_depth():
    a = sim("two-balls", NO_NOISE, 160, 120).frame(10).depth
    b = sim("two-balls", {**NO_NOISE, "misregistration": {"enabled": True, "shift_px": [3, 2]}}, 160, 120).frame(10).depth
    assert np.array_equal(b[2:, 3:], a[:-2, :-3])


def test_depth_range_and_iris():
    s = sim("turn-360", {"iris": {"enabled": True}}, 160, 120)
    d = s.frame(0).depth
    assert d.max() <= 4.0 + 1e-3
    g_dark, g_lit = s.iris.gain(11 * 30), s.iris.gain(20 * 30)  # window opens at 12 s
    assert g_lit < 0.9 * g_dark


@pytest.mark.parametrize("cls", OBJECT_CLASSES)
def test_object_crop(cls):
    img = render_object_crop(cls, size=(64, 48), distance=0.5, background=(0, 0, 255))
    assert img.shape == (48, 64, 3) and img.dtype == np.uint8
    obj = ~((img[..., 0] == 0) & (img[..., 1] == 0) & (img[..., 2] == 255))
    assert 0.02 < obj.mean() < 0.9
