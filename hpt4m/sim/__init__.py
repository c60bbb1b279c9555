"""Synthetic RGB-D scenes with ground truth: scene files -> meshes -> raycast renderer -> sensor model.

    sim = Simulator(load_scene("yaw-sweep"))
    frame = sim.frame(0)          # hpt4m.types.Frame with .truth

A scene's subject wears the marker helmet (subject.head: helmet) or is bare-headed with a real face
(subject.head: face); face_landmarks_head() gives where MediaPipe's 468 landmarks lie on that head.
A scene may hold several people (`subjects:`, issue 24): each is rendered with pixel codes of their own
(hpt4m.types.owner_head(i) / owner_body(i)) and has a PersonTruth in frame.truth.people; the top-level truth
is person 0's.
"""

from __future__ import annotations

from typing import Optional

import numpy as np

from ..types import Frame, Intrinsics
from .face_head import face_landmarks_head
from .render import RenderCamera, World, camera_pose, render_object_crop
from .scene import Scene, load_scene, scene_names
from .sensor import IrisModel, metered_brightness, sense_color, sense_depth
from .trajectory import HeadTrajectory
from .truth import ground_truth

__all__ = ["Simulator", "Scene", "load_scene", "scene_names", "render_object_crop", "face_landmarks_head"]

IRIS_METER_SIZE = (80, 60)  # the exposure meters a small image


class Simulator:
    """Renders frame i of a scene at t = i / fps, with sensor effects and ground truth."""

    def __init__(self, scene: Scene, *, width: Optional[int] = None, height: Optional[int] = None):
        self.scene = scene
        c = scene.camera
        self.fps = c.fps
        self.world = World(scene)
        base = Intrinsics.from_fov(c.width, c.height, c.hfov_deg, c.vfov_deg)
        self.intrinsics = base.scaled(width or c.width, height or c.height) if (width or height) else base
        if width and not height:
            self.intrinsics = base.scaled(width, round(width * c.height / c.width))
        if height and not width:
            self.intrinsics = base.scaled(round(height * c.width / c.height), height)
        self.moving = bool(c.path)  # the camera follows camera.path: its view is rendered anew at every frame
        self.T_world_camera = camera_pose(scene)
        self.view = RenderCamera(self.world, self.T_world_camera, self.intrinsics)
        # one trajectory per person (scene.people() order); trajectory is person 0's, as one-subject code reads it
        self.trajectories = [HeadTrajectory(scene, self.world.object_centres, i) for i in range(len(scene.people()))]
        self.trajectory = self.trajectories[0]
        self.frame_count = max(1, int(round(scene.trajectory.duration * self.fps)))
        self._meter: Optional[RenderCamera] = None
        self.iris = IrisModel(scene.sensor.iris, self.fps, self._metered)

    def camera_at(self, t: float):
        """(T_world_camera (4, 4), its RenderCamera) at time t seconds."""
        if not self.moving:
            return self.T_world_camera, self.view
        T = camera_pose(self.scene, t)
        if not np.array_equal(T, self.view.T_world_camera):
            self.view = RenderCamera(self.world, T, self.intrinsics, shell_analytic=True)
        return T, self.view

    def _metered(self, i: int) -> float:
        t = i / self.fps
        T = camera_pose(self.scene, t) if self.moving else self.T_world_camera
        if self._meter is None or not np.array_equal(T, self._meter.T_world_camera):
            self._meter = RenderCamera(self.world, T, self.intrinsics.scaled(*IRIS_METER_SIZE))
        return metered_brightness(self._meter.render(self.states(t), self.world.lamp_states(t)).radiance)

    def states(self, t: float) -> list:
        """Every person's HeadState at time t seconds, in scene.people() order."""
        return [tr.state(t) for tr in self.trajectories]

    def frame(self, i: int) -> Frame:
        """Frame i (0-based) as the sensor would give it, with .truth."""
        t = i / self.fps
        states = self.states(t)
        T_world_camera, view = self.camera_at(t)
        out = view.render(states, self.world.lamp_states(t))
        s = self.scene.sensor
        color = sense_color(out, s, i, self.iris.gain(i))
        depth = sense_depth(out, s, i)
        truth = ground_truth(self.world, T_world_camera, states, out)
        return Frame(color=color, depth=depth, intrinsics=self.intrinsics, timestamp=t, index=i,
                     registered=True, T_world_camera=T_world_camera.copy(), truth=truth)
