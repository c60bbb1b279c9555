"""A scene whose camera moves along camera.path: every frame's pose, image and ground truth agree."""

import numpy as np
import pytest

from hpt4m.geometry import invert_T, project_points, transform_points
from hpt4m.sim import load_scene
from hpt4m.sim.render import camera_pose
from hpt4m.sources import open_source


def test_camera_path_interpolates_and_waits_at_the_ends():
    scene = load_scene("clustered-moving")
    a, b = (np.asarray(w.position) for w in scene.camera.path)
    assert np.allclose(camera_pose(scene, 20.0)[:3, 3], (a + b) / 2)
    assert np.allclose(camera_pose(scene, -1.0), camera_pose(scene, 0.0))
    assert np.allclose(camera_pose(scene, 99.0)[:3, 3], b)
    # the optical axis keeps the camera's look_at in the image centre all along the path
    for t in (0.0, 13.0, 40.0):
        T = camera_pose(scene, t)
        uv, z = project_points(transform_points(invert_T(T), np.array([scene.camera.look_at])), _intr(160, 120))
        assert z[0] > 0 and np.allclose(uv[0], [79.5, 59.5], atol=1e-6)


def _intr(w, h):
    from hpt4m.types import Intrinsics

    return Intrinsics.from_fov(w, h, 58.0, 45.0)


@pytest.mark.parametrize("t", [1.0, 20.0, 39.0])
def test_moving_frames_carry_their_pose_and_consistent_truth(t):
    with open_source("synthetic:clustered-moving", width=160, height=120) as src:
        src.seek(int(t * src.fps))
        f = src.read()
        world = src.sim.world
    T = f.T_world_camera
    assert np.allclose(T, camera_pose(src.scene, f.timestamp)) and np.allclose(f.truth.T_world_camera, T)
    for o in f.truth.objects:  # objects stand still in the world while the camera moves
        assert np.allclose(transform_points(T, o.position_camera[None])[0], world.object_centres[o.name], atol=1e-9)
    # the depth image agrees with the pose: the ball's centre, projected with this frame's pose, lies just behind the
    # surface measured at its pixel (by about its radius)
    ball = next(o for o in f.truth.objects if o.name == "red_ball")
    uv, z = project_points(ball.position_camera[None], f.intrinsics)
    u, v = np.rint(uv[0]).astype(int)
    assert 0.0 < z[0] - float(f.depth[v, u]) < ball.size.max()
    # and the head pose in the camera frame is the world head pose seen from this camera
    head_w = transform_points(T, f.truth.T_camera_head[:3, 3][None])[0]
    assert abs(head_w[2] - src.scene.subject.head_height) < 0.1


def test_moving_and_static_twins_share_the_world():
    with open_source("synthetic:clustered-moving", width=160, height=120) as m, \
            open_source("synthetic:clustered", width=160, height=120) as s:
        m.seek(300), s.seek(300)
        fm, fs = m.read(), s.read()
    assert not np.allclose(fm.T_world_camera, fs.T_world_camera)
    assert np.allclose(fm.truth.T_world_camera @ fm.truth.T_camera_head, fs.truth.T_world_camera @ fs.truth.T_camera_head)
    assert fm.truth.looking_at == fs.truth.looking_at
