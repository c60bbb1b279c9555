"""Why face-search-room-facing moved the furniture: in face-search-room's own layout no camera that sees all four
bottles also sees the subject's face while they look at the three found ones.

    python scripts/face_search_camera_bound.py            # about 30 s on 2 cores

A grid search: camera centres every 0.35 m over the room at 2.0 and 2.5 m high, aimed at 18 points, with a 58°, 70° or
87° wide view. A camera counts when it sees at least half of each bottle's sample points (in the image, nothing in
between). For each found bottle the subject may stand anywhere on free floor (0.1 m grid) 0.6-2.2 m from it, where
the bottle is in sight and the hidden bottle is not, with the head in the image 1.5-4 m from the camera; the best
such spot gives the smallest angle between the gaze and the line to the camera. A camera scores its worst bottle;
the script prints the best cameras. Every one is over 90° (the face turned away), against the ~60° a face tracker
needs: the bottles stand at the walls, so a camera beyond them, facing the subject, is too near to see them.
"""

from __future__ import annotations

import copy
import itertools

import numpy as np

from hpt4m.geometry import invert_T, project_points, transform_points
from hpt4m.sim import load_scene
from hpt4m.sim.render import World, camera_pose
from hpt4m.sim.trajectory import aim
from hpt4m.sim.truth import visible_from
from hpt4m.types import Intrinsics

FOUND = ("bottle_1", "bottle_2", "bottle_3")


def standing_spots(scene, world):
    """{bottle: (spots (N, 3) head centres, gazes (N, 3) unit)} where the subject sees it and not the hidden one."""
    size_x, size_y = scene.room.size[:2]

    def free(x, y):
        if not (0.35 < x < size_x - 0.35 and 0.35 < y < size_y - 0.35):
            return False
        for f in scene.furniture:
            sx, sy = f.size[:2] if abs(f.yaw_deg) != 90 else f.size[1::-1]
            if abs(x - f.position[0]) < sx / 2 + 0.3 and abs(y - f.position[1]) < sy / 2 + 0.3:
                return False
        return True

    h = scene.subject.head_height
    grid = [np.array([x, y, h]) for x in np.arange(0.4, size_x - 0.3, 0.1) for y in np.arange(0.4, size_y - 0.3, 0.1) if free(x, y)]
    grid = [p for p in grid if not visible_from(world, p, "bottle_hidden")]
    out = {}
    for b in FOUND:
        c = world.object_centres[b]
        spots = [p for p in grid if 0.6 < np.hypot(*(c - p)[:2]) < 2.2 and visible_from(world, p, b)]
        gazes = []
        for p in spots:
            yaw, pitch = aim(p, c)
            gazes.append([np.cos(pitch) * np.cos(yaw), np.cos(pitch) * np.sin(yaw), -np.sin(pitch)])
        out[b] = (np.array(spots), np.array(gazes))
    return out


def sees_all_bottles(world, c, T_camera_world, intr) -> bool:
    for n in world.object_names:
        s = world.object_samples[n]
        uv, z = project_points(transform_points(T_camera_world, s), intr)
        inside = (z > 0.5) & (uv[:, 0] > 15) & (uv[:, 0] < intr.width - 15) & (uv[:, 1] > 15) & (uv[:, 1] < intr.height - 15)
        d = s - c
        dist = np.linalg.norm(d, axis=1)
        t, row, _ = world.static.cast(np.broadcast_to(c, d.shape).copy(), d / dist[:, None])
        clear = (world.static.owner[row] == world.object_names.index(n)) | (t >= dist - 0.01)
        if (inside & clear).mean() < 0.5:
            return False
    return True


def worst_facing(spots, c, T_camera_world, intr) -> tuple[float, dict]:
    """The camera's score: over the found bottles, the worst of each one's best facing angle (degrees)."""
    best = {}
    for b, (p, g) in spots.items():
        v = c - p
        r = np.linalg.norm(v, axis=1)
        ang = np.degrees(np.arccos(np.clip((v / r[:, None] * g).sum(1), -1.0, 1.0)))
        top, z = project_points(transform_points(T_camera_world, p + [0, 0, 0.1]), intr)
        low, _ = project_points(transform_points(T_camera_world, p - [0, 0, 0.1]), intr)
        ok = (r > 1.5) & (r < 4.0) & (z > 0) & (top[:, 0] > 30) & (top[:, 0] < intr.width - 30) & (top[:, 1] > 20) & (low[:, 1] < intr.height - 20)
        best[b] = float(np.min(np.where(ok, ang, 999.0)))
    return max(best.values()), best


def main() -> None:
    scene = load_scene("face-search-room")
    world = World(scene)
    spots = standing_spots(scene, world)
    size_x, size_y = scene.room.size[:2]
    looks = [np.array(p) for p in itertools.product((1.5, 2.5, 3.5), (1.5, 2.5, 3.5), (0.3, 0.9))]
    scored = []
    for hfov in (58.0, 70.0, 87.0):
        vfov = float(np.degrees(2 * np.arctan(0.75 * np.tan(np.radians(hfov / 2)))))  # square pixels at 4:3
        intr = Intrinsics.from_fov(640, 480, hfov, vfov)
        for c in itertools.product(np.arange(0.2, size_x - 0.1, 0.35), np.arange(0.1, size_y - 0.05, 0.35), (2.0, 2.5)):
            c = np.array(c)
            for look in looks:
                if np.linalg.norm(look[:2] - c[:2]) < 0.6:
                    continue
                sc = copy.deepcopy(scene)
                sc.camera.position, sc.camera.look_at = list(c), list(look)
                T_camera_world = invert_T(camera_pose(sc))
                if sees_all_bottles(world, c, T_camera_world, intr):
                    worst, best = worst_facing(spots, c, T_camera_world, intr)
                    scored.append((worst, hfov, c.round(2).tolist(), look.tolist(), {b: round(a) for b, a in best.items()}))
    scored.sort(key=lambda s: s[0])
    print(f"{len(scored)} camera poses see all four bottles; the best, by the worst bottle's facing angle:")
    for worst, hfov, c, look, best in scored[:5]:
        print(f"  {worst:.0f}°  hfov {hfov:.0f}°, camera {c} looking at {look}: {best}")


if __name__ == "__main__":
    main()
