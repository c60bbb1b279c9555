"""Random table-top clutter scenes for training: a table, objects on it, a camera and lights, rendered by the
simulator with its sensor model."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .augment import random_color


SCENE_IMAGE = (640, 480)  # the scene camera's resolution and field of view (an Xtion, like the scenes)
SCENE_FOV = (58.0, 45.0)


def random_table(rng: np.random.Generator, room_size) -> "Furniture":
    """A table of random size and colour in the middle of the room, at a random yaw."""
    from ...sim.scene import Furniture

    size = [float(rng.uniform(0.6, 1.6)), float(rng.uniform(0.5, 1.0)), float(rng.uniform(0.45, 0.95))]
    color = [int(v) for v in random_color(rng)]
    pos = [room_size[0] / 2, room_size[1] / 2, 0.0]
    return Furniture(name="table", kind="table", position=pos, yaw_deg=float(rng.uniform(0, 360)), size=size, color=color)


def place_on_table(rng: np.random.Generator, table, classes: list[str], *, spacing=(0.12, 0.35)) -> list[tuple[float, float]]:
    """World (x, y) of each object: the first anywhere on the top, each next one `spacing` metres from a random
    earlier one and at least spacing[0] from all (clutter, not a grid); objects that find no room are left out."""
    from ...geometry import euler_to_R

    R = euler_to_R(np.radians(table.yaw_deg))[:2, :2]
    half = np.array(table.size[:2]) / 2 - 0.06  # keep bases on the top
    placed: list[np.ndarray] = []  # table-frame (x, y)
    for _ in classes:
        for _try in range(30):
            if not placed:
                p = rng.uniform(-half, half)
            else:
                a, r = rng.uniform(0, 2 * np.pi), rng.uniform(*spacing)
                p = placed[int(rng.integers(len(placed)))] + r * np.array([np.cos(a), np.sin(a)])
            if (np.abs(p) <= half).all() and all(np.linalg.norm(p - q) >= spacing[0] for q in placed):
                placed.append(p)
                break
    centre = np.array(table.position[:2])
    return [tuple(float(v) for v in centre + R @ p) for p in placed]


def random_camera(rng: np.random.Generator, target: np.ndarray, *, distance=(0.7, 3.5), elevation_deg=(10.0, 60.0)):
    """(position, look_at) of a camera `distance` from `target`, `elevation_deg` above it, at any azimuth,
    aimed near the target (so the objects fall anywhere in the frame, not only at its centre)."""
    d, e, a = rng.uniform(*distance), np.radians(rng.uniform(*elevation_deg)), rng.uniform(0, 2 * np.pi)
    pos = target + d * np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])
    look = target + rng.normal(0, 0.08 * d, 3)
    return pos, look


def random_table_scene(rng: np.random.Generator, classes: list[str], *, n_objects=(2, 6)):
    """A Scene: a room, a random table, 2-6 objects of `classes` (drawn by the caller) at random yaws, random
    lights and ambient, and a random camera looking at the table top; no subject."""
    from ...sim.scene import PointLight, Room, Scene, SceneCamera, SceneObject

    n = int(rng.integers(n_objects[0], n_objects[1] + 1))
    picked = [classes[int(i)] for i in rng.integers(len(classes), size=n)]
    room = Room(size=[9.0, 9.0, 3.0], floor_color=[int(v) for v in random_color(rng)],
                wall_color=[int(v) for v in random_color(rng)], ceiling_color=[220, 220, 220])
    table = random_table(rng, room.size)
    top = table.size[2]
    spots = place_on_table(rng, table, picked)
    objects = [SceneObject(name=f"o{i}", cls=c, position=[x, y, top], yaw_deg=float(rng.uniform(0, 360)))
               for i, (c, (x, y)) in enumerate(zip(picked, spots))]
    if objects:  # aim at the clutter
        target = np.array([np.mean([o.position[0] for o in objects]), np.mean([o.position[1] for o in objects]), top + 0.05])
    else:
        target = np.array([*table.position[:2], top])
    pos, look = random_camera(rng, target)
    room.size[2] = float(max(3.0, pos[2] + 0.4))  # high cameras stay under the ceiling
    cx, cy = room.size[0] / 2, room.size[1] / 2
    lights = [PointLight(position=[float(cx + rng.uniform(-2, 2)), float(cy + rng.uniform(-2, 2)), float(rng.uniform(1.8, 2.9))],
                         intensity=float(rng.uniform(0.15, 0.6))) for _ in range(int(rng.integers(1, 4)))]
    camera = SceneCamera(position=[float(v) for v in pos], look_at=[float(v) for v in look], width=SCENE_IMAGE[0],
                         height=SCENE_IMAGE[1], hfov_deg=SCENE_FOV[0], vfov_deg=SCENE_FOV[1])
    scene = Scene(name="table-clutter", camera=camera, room=room, furniture=[table], objects=objects,
                  ambient=float(rng.uniform(0.2, 0.5)), lights=lights)
    scene.subject.body.enabled = False
    return scene


def render_scene_image(scene, rng: np.random.Generator) -> tuple[NDArray[np.uint8], NDArray[np.int32]]:
    """(colour (H, W, 3) uint8 RGB, owner (H, W) int32 object index or < 0) of the scene camera, through the
    sensor model: colour noise of a random strength and the auto-exposure gain settled on this view."""
    from ...sim.render import RenderCamera, World, camera_pose
    from ...sim.sensor import metered_brightness, sense_color
    from ...types import Intrinsics

    c = scene.camera
    view = RenderCamera(World(scene), camera_pose(scene), Intrinsics.from_fov(c.width, c.height, c.hfov_deg, c.vfov_deg))
    out = view.render(None, [])
    iris = scene.sensor.iris
    gain = float(np.clip(rng.uniform(0.35, 0.5) / max(metered_brightness(out.radiance), 1e-3), iris.min_gain, iris.max_gain))
    scene.sensor.color_noise.sigma = float(rng.uniform(1.0, 6.0))
    color = sense_color(out, scene.sensor, int(rng.integers(1 << 30)), gain)
    return color, out.owner
