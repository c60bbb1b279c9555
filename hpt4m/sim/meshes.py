"""Triangle meshes of the simulator world: room, furniture, objects of interest, helmet and body.

Every builder returns a list of Parts (a mesh with one material) in its own frame: objects and
furniture stand on z = 0 with x forward; the helmet is in the head frame (x forward, y left, z up,
origin at the head centre); the body is in a frame on the floor under the head centre.
Albedo colours are RGB 0..1, chosen for HSV segmentation: only the helmet is saturated orange, only
the marker balls tennis-ball yellow and blue (the orange-and-white cup is orange on purpose).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np
import open3d as o3d
from numpy.typing import NDArray

from ..geometry import euler_to_R, make_T

HELMET_ORANGE = (255, 120, 0)
BALL_YELLOW = (215, 230, 40)
BALL_BLUE = (30, 70, 220)


@dataclass
class Part:
    """One mesh with one material."""

    mesh: o3d.geometry.TriangleMesh
    color: NDArray[np.float64]  # (3,) albedo RGB 0..1
    smooth: bool = False  # shade with interpolated vertex normals (curved surfaces)
    emissive: float = 0.0  # > 0: a light panel of this radiance (ignores shading)
    owner: Optional[str] = None  # object/furniture instance name this part belongs to
    texture: Optional[NDArray[np.uint8]] = None  # (S, S, 3) RGB albedo map replacing `color` (the face, posters)
    tri_uv: Optional[NDArray[np.float32]] = None  # (T, 3, 2) texture coordinates of each triangle's corners, v down


def rgb(c) -> NDArray[np.float64]:
    return np.asarray(c, dtype=np.float64) / 255.0


def _finish(m: o3d.geometry.TriangleMesh, T: Optional[NDArray] = None) -> o3d.geometry.TriangleMesh:
    if T is not None:
        m.transform(T)
    m.compute_vertex_normals()
    m.compute_triangle_normals()
    return m


def box(size, center, color, *, R: Optional[NDArray] = None) -> Part:
    """Axis-aligned (or rotated by R about its centre) box of extent `size` centred at `center`."""
    sx, sy, sz = size
    m = o3d.geometry.TriangleMesh.create_box(sx, sy, sz)
    m.translate((-sx / 2, -sy / 2, -sz / 2))
    return Part(_finish(m, make_T(np.eye(3) if R is None else R, center)), rgb(color))


def _axis_R(axis: str) -> NDArray:
    if axis == "z":
        return np.eye(3)
    if axis == "x":
        return euler_to_R(0.0, np.pi / 2, 0.0)
    return euler_to_R(0.0, 0.0, np.pi / 2)


def cylinder(radius, height, center, color, *, axis: str = "z", scale_y: float = 1.0, resolution: int = 24) -> Part:
    """Cylinder of `height` along `axis` centred at `center` (elliptic when scale_y != 1)."""
    m = o3d.geometry.TriangleMesh.create_cylinder(radius, height, resolution=resolution, split=1)
    if scale_y != 1.0:
        v = np.asarray(m.vertices)
        v[:, 1] *= scale_y
        m.vertices = o3d.utility.Vector3dVector(v)
    return Part(_finish(m, make_T(_axis_R(axis), center)), rgb(color), smooth=False)


def ellipsoid(radii, center, color, *, resolution: int = 20, upper_only: bool = False) -> Part:
    """Ellipsoid with semi-axes `radii`; `upper_only` keeps the z >= 0 half (a dome, open below)."""
    m = o3d.geometry.TriangleMesh.create_sphere(1.0, resolution=resolution)
    if upper_only:
        v = np.asarray(m.vertices)
        tri = np.asarray(m.triangles)
        keep = (v[tri][:, :, 2] >= -1e-6).all(axis=1)
        m.remove_triangles_by_mask(~keep)
        m.remove_unreferenced_vertices()
    v = np.asarray(m.vertices) * np.asarray(radii, dtype=np.float64)
    m.vertices = o3d.utility.Vector3dVector(v)
    return Part(_finish(m, make_T(np.eye(3), center)), rgb(color), smooth=True)


def sphere(radius, center, color, *, resolution: int = 20) -> Part:
    return ellipsoid((radius, radius, radius), center, color, resolution=resolution)


def cone(radius, height, base_center, color, *, resolution: int = 24) -> Part:
    """Cone standing on its base at `base_center`, tip up."""
    m = o3d.geometry.TriangleMesh.create_cone(radius, height, resolution=resolution, split=1)
    return Part(_finish(m, make_T(np.eye(3), base_center)), rgb(color), smooth=True)


def transform_parts(parts: list[Part], T: NDArray, owner: Optional[str] = None) -> list[Part]:
    """Copies of the parts moved by T (normals recomputed), tagged with `owner`."""
    out = []
    for p in parts:
        m = o3d.geometry.TriangleMesh(p.mesh)
        out.append(Part(_finish(m, T), p.color, p.smooth, p.emissive, owner if owner is not None else p.owner))
    return out


# ---------------------------------------------------------------- objects of interest


def _smooth(p: Part) -> Part:
    p.smooth = True
    return p


def object_parts(cls: str) -> list[Part]:
    """Meshes of one object class standing on z = 0, x forward."""
    if cls == "green_bottle":  # a 1 l soda bottle
        g = (35, 135, 55)
        return [
            _smooth(cylinder(0.042, 0.20, (0, 0, 0.10), g)),
            cone(0.042, 0.075, (0, 0, 0.20), g),
            _smooth(cylinder(0.0135, 0.035, (0, 0, 0.275), g)),
            cylinder(0.015, 0.016, (0, 0, 0.298), (30, 100, 45)),
        ]
    if cls == "red_ball":
        return [sphere(0.05, (0, 0, 0.05), (200, 30, 30), resolution=24)]
    if cls == "green_cup":
        g = (60, 160, 70)
        return [
            _smooth(cylinder(0.04, 0.10, (0, 0, 0.05), g)),
            cylinder(0.034, 0.004, (0, 0, 0.099), (30, 80, 35)),  # the dark inside seen from above
            box((0.012, 0.012, 0.06), (0, -0.05, 0.05), g),  # handle
        ]
    if cls == "orange_white_cup":
        return [
            _smooth(cylinder(0.045, 0.09, (0, 0, 0.045), (240, 110, 20))),
            _smooth(cylinder(0.045, 0.05, (0, 0, 0.115), (235, 235, 230))),
            cylinder(0.039, 0.004, (0, 0, 0.139), (120, 60, 20)),
        ]
    if cls == "paddle":  # lying on the table, blade towards +x
        return [
            cylinder(0.075, 0.012, (0.05, 0, 0.006), (190, 30, 35), scale_y=0.92),
            box((0.10, 0.026, 0.022), (-0.07, 0, 0.011), (175, 140, 100)),
        ]
    if cls == "screwdriver":  # lying on the table along x
        return [
            _smooth(cylinder(0.015, 0.10, (-0.06, 0, 0.015), (40, 40, 45), axis="x")),
            _smooth(cylinder(0.0155, 0.03, (-0.09, 0, 0.015), (170, 35, 40), axis="x")),
            _smooth(cylinder(0.0035, 0.13, (0.055, 0, 0.015), (170, 170, 175), axis="x")),
        ]
    if cls == "drill":  # a cordless drill standing on its battery, chuck towards +x
        red, black = (175, 30, 35), (35, 35, 38)
        return [
            box((0.10, 0.075, 0.055), (0.0, 0, 0.0275), black),  # battery
            _smooth(cylinder(0.022, 0.12, (0.0, 0, 0.115), black, scale_y=0.9)),  # grip
            box((0.19, 0.062, 0.08), (0.02, 0, 0.215), red),  # motor body
            _smooth(cylinder(0.02, 0.045, (0.137, 0, 0.215), black, axis="x")),  # chuck
            _smooth(cylinder(0.004, 0.05, (0.18, 0, 0.215), (170, 170, 175), axis="x")),  # bit
        ]
    raise ValueError(f"unknown object class {cls!r}")


# ---------------------------------------------------------------- furniture and room


FURNITURE_COLORS = {
    "table": (175, 170, 160),
    "box": (165, 138, 105),
    "chair": (70, 70, 75),
    "bench": (150, 140, 130),
    "shelf": (160, 150, 140),
}


def furniture_parts(kind: str, size, color=None) -> list[Part]:
    """Meshes of one piece of furniture of extent `size` = (x, y, z), standing on z = 0."""
    sx, sy, sz = size
    c = FURNITURE_COLORS[kind] if color is None else color
    if kind in ("table", "bench"):
        top, leg = 0.04, 0.05
        parts = [box((sx, sy, top), (0, 0, sz - top / 2), c)]
        for ix in (-1, 1):
            for iy in (-1, 1):
                parts.append(box((leg, leg, sz - top), (ix * (sx / 2 - leg), iy * (sy / 2 - leg), (sz - top) / 2), (90, 90, 95)))
        return parts
    if kind == "box":
        return [box((sx, sy, sz), (0, 0, sz / 2), c)]
    if kind == "chair":  # seat at 0.45 of the height, back rest along -x
        seat_h = 0.45 * sz / 0.9 if sz > 0.5 else sz / 2
        parts = [box((sx, sy, 0.04), (0, 0, seat_h), c), box((0.04, sy, sz - seat_h), (-sx / 2 + 0.02, 0, seat_h + (sz - seat_h) / 2), c)]
        for ix in (-1, 1):
            for iy in (-1, 1):
                parts.append(box((0.035, 0.035, seat_h), (ix * (sx / 2 - 0.03), iy * (sy / 2 - 0.03), seat_h / 2), c))
        return parts
    if kind == "shelf":
        t = 0.025
        parts = [box((sx, t, sz), (0, -sy / 2 + t / 2, sz / 2), c), box((sx, t, sz), (0, sy / 2 - t / 2, sz / 2), c),
                 box((t, sy, sz), (-sx / 2 + t / 2, 0, sz / 2), c)]
        for k in range(4):
            parts.append(box((sx, sy, t), (0, 0, t / 2 + k * (sz - t) / 3), c))
        return parts
    raise ValueError(f"unknown furniture kind {kind!r}")


def room_parts(size, floor_color, wall_color, ceiling_color) -> list[Part]:
    """Floor, four walls and ceiling of a room spanning [0, x] x [0, y] x [0, z] (slabs outside it)."""
    x, y, z = size
    t = 0.05
    return [
        box((x + 2 * t, y + 2 * t, t), (x / 2, y / 2, -t / 2), floor_color),
        box((x + 2 * t, y + 2 * t, t), (x / 2, y / 2, z + t / 2), ceiling_color),
        box((t, y, z), (-t / 2, y / 2, z / 2), wall_color),
        box((t, y, z), (x + t / 2, y / 2, z / 2), wall_color),
        box((x, t, z), (x / 2, -t / 2, z / 2), wall_color),
        box((x, t, z), (x / 2, y + t / 2, z / 2), wall_color),
    ]


# ---------------------------------------------------------------- the subject


def helmet_parts(balls, ball_radius: float, skin_color=(205, 165, 140)) -> list[Part]:
    """Head, orange construction helmet and marker balls in the head frame.

    balls: sequence of hpt4m.config.HelmetBall (name, color, position in the head frame).
    """
    parts = [
        ellipsoid((0.095, 0.078, 0.112), (-0.005, 0, -0.015), skin_color),  # head
        sphere(0.016, (0.088, 0, -0.035), skin_color, resolution=8),  # nose
        ellipsoid((0.135, 0.118, 0.14), (0, 0, 0.04), HELMET_ORANGE, resolution=24, upper_only=True),  # dome
        _smooth(cylinder(0.142, 0.012, (0.012, 0, 0.041), HELMET_ORANGE, scale_y=0.88, resolution=32)),  # brim
        _smooth(cylinder(0.1, 0.012, (0.075, 0, 0.041), HELMET_ORANGE, scale_y=1.1, resolution=32)),  # peak
    ]
    for b in balls:
        p = np.asarray(b.position, dtype=np.float64)
        parts.append(sphere(ball_radius, p, BALL_BLUE if b.color == "blue" else BALL_YELLOW, resolution=20))
        # a thin stalk mounts the ball on the shell
        r = float(np.linalg.norm(p))
        if r > 1e-6:
            mid = p * (1 - 0.5 * (0.5 * r) / r)
            m = o3d.geometry.TriangleMesh.create_cylinder(0.006, 0.5 * r, resolution=8)
            R = _rot_z_to(p / r)
            parts.append(Part(_finish(m, make_T(R, mid)), rgb((50, 50, 50))))
    return parts


def _rot_z_to(d: NDArray) -> NDArray:
    """A rotation taking +z to unit vector d."""
    z = np.array([0.0, 0.0, 1.0])
    v = np.cross(z, d)
    c = float(np.dot(z, d))
    if np.linalg.norm(v) < 1e-9:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    vx = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + vx + vx @ vx * (1 / (1 + c))


def body_parts(head_height: float, shirt, trousers, skin) -> list[Part]:
    """Neck, torso, arms and legs in the body frame (on the floor under the head centre, x forward)."""
    h = head_height
    hip, shoulder = h - 0.82, h - 0.26
    return [
        _smooth(cylinder(0.05, 0.16, (-0.01, 0, h - 0.17), skin)),  # neck
        _smooth(cylinder(0.11, shoulder - hip, (-0.02, 0, (shoulder + hip) / 2), shirt, scale_y=1.8)),  # torso
        cylinder(0.045, 0.58, (-0.02, 0.245, shoulder - 0.29), shirt, resolution=12),
        cylinder(0.045, 0.58, (-0.02, -0.245, shoulder - 0.29), shirt, resolution=12),
        sphere(0.045, (-0.02, 0.245, shoulder - 0.62), skin, resolution=8),
        sphere(0.045, (-0.02, -0.245, shoulder - 0.62), skin, resolution=8),
        cylinder(0.07, hip, (-0.02, 0.1, hip / 2), trousers, resolution=12),
        cylinder(0.07, hip, (-0.02, -0.1, hip / 2), trousers, resolution=12),
        box((0.26, 0.1, 0.07), (0.03, 0.1, 0.035), (40, 40, 40)),
        box((0.26, 0.1, 0.07), (0.03, -0.1, 0.035), (40, 40, 40)),
    ]
