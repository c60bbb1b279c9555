"""Raycast renderer: one ray per pixel of a pinhole camera into Open3D RaycastingScenes.

The static world (room, furniture, objects, lamps, posters) is one RaycastingScene, cast once per
camera and cached. A moving camera, whose static view is made anew every frame, meets the room's six slabs
and the solid boxes (furniture, lamps) by arithmetic, and casts only the rays that may meet a mesh part (objects,
posters: those inside the projection of its bounding box) or whose arithmetic answer is too close to call
(RenderCamera(shell_analytic=True)). Each person is two rigid groups (head + helmet + balls, or the bare face head;
and body), each a prebuilt RaycastingScene into which the camera rays are transformed per frame, and only
the rays inside the group's projected bounding box are cast. The nearest hit wins. Shading is ambient +
diffuse from point lights (vectorised numpy), with interpolated vertex normals on curved parts so balls
look round. Textured parts (the face, posters) take their albedo from a mip-mapped texture, blended at the
level that puts one texel on a pixel (trilinear), so a distant face is neither aliased nor sharper than the
camera's pixel grid; the sensor model then blurs it as the lens does (hpt4m.sim.sensor).
The output is linear radiance before the sensor (1.0 = a white surface fully lit).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Sequence, Union

import cv2
import numpy as np
import open3d as o3d
from numpy.typing import NDArray

from ..geometry import euler_to_R, invert_T, look_at_R, make_T, project, rotation_T, transform_points
from ..types import OWNER_NONE, Intrinsics, owner_body, owner_head
from .face_head import face_head_parts, poster_part
from .meshes import Part, body_parts, box, furniture_parts, helmet_parts, object_parts, room_parts, transform_parts
from .scene import Scene
from .trajectory import HeadState

INVALID = o3d.t.geometry.RaycastingScene.INVALID_ID

N_ROOM_SLABS = 6  # room_parts(): floor, ceiling, walls at x = 0, x = X, y = 0, y = Y, the static group's rows 0-5
# the slab a ray leaving the room's interior box meets: by axis (x, y, z), towards the low and the high side
_SLAB_ROW = np.array([[2, 3], [4, 5], [0, 1]], np.int64)

FACE_TEXTURE_SPAN = 0.16  # metres of face across the width of the canonical mesh's UV square


class RaycastGroup:
    """Parts rigid in one frame, in one RaycastingScene, with per-geometry materials."""

    def __init__(self, parts: list[Part], owner_index: Optional[dict[str, int]] = None):
        self.scene = o3d.t.geometry.RaycastingScene()
        owner_index = owner_index or {}
        n = len(parts)
        self.color = np.zeros((n + 1, 3), np.float32)  # row n: no hit
        self.emissive = np.zeros(n + 1, np.float32)
        self.owner = np.full(n + 1, OWNER_NONE, np.int32)
        self.smooth = np.zeros(n + 1, bool)
        tri_vn, offsets = [], []
        off = 0
        verts = []
        for i, p in enumerate(parts):
            gid = self.scene.add_triangles(o3d.t.geometry.TriangleMesh.from_legacy(p.mesh))
            assert gid == i
            self.color[i] = p.color
            self.emissive[i] = p.emissive
            self.owner[i] = owner_index.get(p.owner, OWNER_NONE) if p.owner is not None else OWNER_NONE
            tri = np.asarray(p.mesh.triangles)
            self.smooth[i] = p.smooth
            if p.smooth:
                vn = np.asarray(p.mesh.vertex_normals)[tri]  # (T, 3, 3)
            else:
                tn = np.asarray(p.mesh.triangle_normals)
                vn = np.repeat(tn[:, None, :], 3, axis=1)
            tri_vn.append(vn.astype(np.float32))
            offsets.append(off)
            off += len(tri)
            verts.append(np.asarray(p.mesh.vertices))
        self.tri_vn = np.concatenate(tri_vn) if tri_vn else np.zeros((0, 3, 3), np.float32)
        self.offsets = np.array(offsets + [0], np.int64)
        # textured parts (the face): row -> (mip pyramid of float32 albedo maps, (T, 3, 2) corner uvs)
        self.textures = {i: (mip_pyramid(p.texture), p.tri_uv) for i, p in enumerate(parts) if p.texture is not None}
        allv = np.concatenate(verts) if verts else np.zeros((1, 3))
        self.aabb = np.stack([allv.min(0), allv.max(0)])  # (2, 3) in the group frame

    def cast(self, origins: NDArray, dirs: NDArray) -> tuple[NDArray, NDArray, NDArray]:
        """Cast rays (N, 3) origins and unit dirs in the group frame.

        Returns (t (N,) float32 metres, inf where no hit; material row (N,) int64, len(parts) where
        no hit; normal (N, 3) float32 unit, in the group frame).
        """
        t, row, normal, _ = self._cast(origins, dirs)
        return t, row, normal

    def cast_albedo(self, origins: NDArray, dirs: NDArray, texels_per_px) -> tuple[NDArray, NDArray, NDArray, NDArray]:
        """cast() plus the albedo (N, 3) of each hit: the part's colour, or its texture sampled at the
        mip level that puts about one texel on a pixel (`texels_per_px` at level 0: one figure, or a
        dict from part row to figure)."""
        t, row, normal, ans = self._cast(origins, dirs)
        albedo = self.color[row]
        for r, (pyramid, tri_uv) in self.textures.items():
            m = row == r
            if not m.any():
                continue
            pid = ans["primitive_ids"].numpy()[m].astype(np.int64)
            b = ans["primitive_uvs"].numpy()[m]
            c = tri_uv[pid]  # (M, 3, 2)
            uv = (1.0 - b[:, 0:1] - b[:, 1:2]) * c[:, 0] + b[:, 0:1] * c[:, 1] + b[:, 1:2] * c[:, 2]
            tpp = texels_per_px[r] if isinstance(texels_per_px, dict) else texels_per_px
            albedo[m] = sample_trilinear(pyramid, uv, tpp)
        return t, row, normal, albedo

    def _cast(self, origins: NDArray, dirs: NDArray):
        rays = np.empty((len(dirs), 6), np.float32)  # filled in place: no concatenated copy cast again
        rays[:, :3] = origins
        rays[:, 3:] = dirs
        ans = self.scene.cast_rays(o3d.core.Tensor(rays))
        t = ans["t_hit"].numpy()
        gid = ans["geometry_ids"].numpy().astype(np.int64)
        hit = gid != INVALID
        n_parts = len(self.color) - 1
        row = np.where(hit, gid, n_parts)
        normal = ans["primitive_normals"].numpy()
        sm = self.smooth[row]  # curved parts: interpolate the vertex normals (round balls, not facets)
        if sm.any():
            pid = ans["primitive_ids"].numpy()[sm].astype(np.int64)
            uv = ans["primitive_uvs"].numpy()[sm]
            vn = self.tri_vn[self.offsets[gid[sm]] + pid]  # (M, 3, 3)
            w0 = 1.0 - uv[:, 0] - uv[:, 1]
            nn = w0[:, None] * vn[:, 0] + uv[:, 0:1] * vn[:, 1] + uv[:, 1:2] * vn[:, 2]
            nn /= np.maximum(np.linalg.norm(nn, axis=1, keepdims=True), 1e-9)
            normal[sm] = nn
        return t, row, normal, ans


def mip_pyramid(texture: NDArray[np.uint8]) -> list[NDArray[np.float32]]:
    """Albedo maps 0..1 at full, half, quarter ... resolution down to 16 texels (area-averaged)."""
    levels = [texture.astype(np.float32) / 255.0]
    while levels[-1].shape[0] > 16:
        h, w = levels[-1].shape[:2]
        levels.append(cv2.resize(levels[-1], (w // 2, h // 2), interpolation=cv2.INTER_AREA))
    return levels


def sample_trilinear(pyramid: list[NDArray[np.float32]], uv: NDArray, texels_per_px: float) -> NDArray[np.float32]:
    """The texture at uv (N, 2) as a pixel that sees `texels_per_px` full-resolution texels across sees it: the
    mip level of exactly one texel per pixel, blended between the two levels round it (trilinear), so that a
    small face carries no finer detail than the camera's pixels can (the coarser of two whole levels alone
    would blur; the finer would alias, up to two texels a pixel)."""
    lod = float(np.clip(np.log2(max(texels_per_px, 1.0)), 0, len(pyramid) - 1))
    lo = int(np.floor(lod))
    a = lod - lo
    out = sample_bilinear(pyramid[lo], uv)
    if a > 1e-6 and lo + 1 < len(pyramid):
        out = (1 - a) * out + a * sample_bilinear(pyramid[lo + 1], uv)
    return out.astype(np.float32)


def sample_bilinear(img: NDArray[np.float32], uv: NDArray) -> NDArray[np.float32]:
    """img (H, W, 3) at texture coordinates uv (N, 2) in 0..1 (v down), bilinear, edges clamped."""
    H, W = img.shape[:2]
    x = np.clip(uv[:, 0] * W - 0.5, 0, W - 1)
    y = np.clip(uv[:, 1] * H - 0.5, 0, H - 1)
    x0, y0 = np.minimum(x.astype(np.int64), W - 2), np.minimum(y.astype(np.int64), H - 2)
    fx, fy = (x - x0)[:, None], (y - y0)[:, None]
    top = img[y0, x0] * (1 - fx) + img[y0, x0 + 1] * fx
    bot = img[y0 + 1, x0] * (1 - fx) + img[y0 + 1, x0 + 1] * fx
    return (top * (1 - fy) + bot * fy).astype(np.float32)


@dataclass
class Lights:
    ambient: float
    positions: NDArray[np.float32]  # (L, 3)
    intensities: NDArray[np.float32]  # (L,)


def _dot(a: NDArray, b: NDArray) -> NDArray:
    """Row-wise dot products of (N, 3) arrays: np.einsum("ij,ij->i", a, b) bit for bit (the same products summed in
    the same order), 3-5x faster (einsum takes a generic loop for an inner length of 3)."""
    return a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1] + a[:, 2] * b[:, 2]


def shade(points: NDArray, normals: NDArray, dirs: NDArray, albedo: NDArray, lights: Lights) -> tuple[NDArray, NDArray]:
    """Ambient + diffuse radiance (N, 3) and cos of the incidence angle (N,) of hits seen along `dirs`.

    Normals are flipped to face the viewer, so walls seen from inside are lit correctly.
    """
    return shade_columns(tuple(np.ascontiguousarray(points[:, j]) for j in range(3)), tuple(normals[:, j] for j in range(3)),
                         tuple(dirs[:, j] for j in range(3)), albedo, lights)


BOX_EPS = 1e-5  # relative: answers closer than this (edges, silhouettes, ties) are left to the cast
SHADE_CHUNK = 65536  # pixels shaded at a time: a chunk's dozen float32 buffers stay in cache (a whole 640x480 view
# at once runs from memory, twice as slow: 14 against 7 ms)


def shade_columns(p: tuple, n: tuple, d: tuple, albedo: NDArray, lights: Lights) -> tuple[NDArray, NDArray]:
    """shade() on points, normals and dirs given as three (N,) float32 columns each (x, y, z): one array per
    coordinate and reused buffers, the same float32 operations in the same order as _dot over (N, 3) arrays (bit
    for bit), without a strided (N, 3) temporary per light; SHADE_CHUNK pixels at a time (each pixel's arithmetic
    is its own, so chunks change no bit)."""
    N = len(p[0])
    if N <= SHADE_CHUNK:
        return _shade_chunk(p, n, d, albedo, lights)
    rad, cos = np.empty((N, 3), np.float32), np.empty(N, np.float32)
    for a in range(0, N, SHADE_CHUNK):
        sl = slice(a, a + SHADE_CHUNK)
        rad[sl], cos[sl] = _shade_chunk(tuple(c[sl] for c in p), tuple(c[sl] for c in n), tuple(c[sl] for c in d),
                                        albedo[sl], lights)
    return rad, cos


def _shade_chunk(p: tuple, n: tuple, d: tuple, albedo: NDArray, lights: Lights) -> tuple[NDArray, NDArray]:
    px, py, pz = p
    cos_v = -(n[0] * d[0] + n[1] * d[1] + n[2] * d[2])
    s = np.sign(cos_v + 1e-12).astype(np.float32)
    nx, ny, nz = (c * s for c in n)
    k = np.full(len(px), lights.ambient, np.float32)
    lx, ly, lz, d2, nd, tmp = (np.empty(len(px), np.float32) for _ in range(6))
    one, floor = np.float32(1.0), np.float32(1e-12)
    for lp, li in zip(lights.positions, lights.intensities):
        np.subtract(lp[0], px, out=lx)
        np.subtract(lp[1], py, out=ly)
        np.subtract(lp[2], pz, out=lz)
        np.multiply(lx, lx, out=d2)
        d2 += np.multiply(ly, ly, out=tmp)
        d2 += np.multiply(lz, lz, out=tmp)
        np.maximum(d2, floor, out=d2)
        np.divide(one, np.sqrt(d2, out=d2), out=d2)  # 1 / distance
        np.multiply(nx, lx, out=nd)
        nd += np.multiply(ny, ly, out=tmp)
        nd += np.multiply(nz, lz, out=tmp)
        nd *= d2
        np.maximum(nd, 0.0, out=nd)
        nd *= li
        k += nd
    return albedo * k[:, None], np.abs(cos_v)


def oriented_box(mesh: o3d.geometry.TriangleMesh) -> Optional[tuple[NDArray, NDArray, NDArray]]:
    """(centre (3,), axes (3, 3) as columns, half extents (3,)) of a mesh that is a box (8 corners, 12 triangles, the
    corners at the half extents along three orthogonal face normals), else None."""
    v, tri = np.asarray(mesh.vertices), np.asarray(mesh.triangles)
    if len(v) != 8 or len(tri) != 12:
        return None
    e1, e2 = v[tri[:, 1]] - v[tri[:, 0]], v[tri[:, 2]] - v[tri[:, 0]]
    n = np.cross(e1, e2)
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
    a0 = n[0]
    a1 = n[np.argmin(np.abs(n @ a0))]
    if abs(a1 @ a0) > 1e-9:
        return None
    A = np.stack([a0, a1, np.cross(a0, a1)], axis=1)
    c = v.mean(0)
    local = (v - c) @ A
    h = np.abs(local).max(0)
    if not (np.allclose(np.abs(local), h, rtol=0, atol=1e-9) and (h > 1e-6).all()):
        return None
    return c, A, h


def camera_pose(scene: Scene, t: float = 0.0) -> NDArray[np.float64]:
    """T_world_camera of the scene camera at time t seconds (OpenCV camera axes: x right, y down, z forward).

    Along camera.path the centre and the point looked at move linearly between waypoints."""
    c = scene.camera
    pos = np.asarray(c.position, dtype=np.float64)
    look = None if c.look_at is None else np.asarray(c.look_at, dtype=np.float64)
    if c.path:
        ts = np.array([w.t for w in c.path])
        j = int(np.clip(np.searchsorted(ts, t), 1, len(ts) - 1)) if len(ts) > 1 else 0
        w0, w1 = c.path[max(j - 1, 0)], c.path[j]
        a = float(np.clip((t - w0.t) / (w1.t - w0.t), 0.0, 1.0)) if w1.t > w0.t else 0.0
        pos = (1 - a) * np.asarray(w0.position, dtype=np.float64) + a * np.asarray(w1.position, dtype=np.float64)
        l0, l1 = (look if w.look_at is None else np.asarray(w.look_at, dtype=np.float64) for w in (w0, w1))
        look = None if l0 is None or l1 is None else (1 - a) * l0 + a * l1
    if look is not None:
        fwd = look - pos
    else:
        fwd = euler_to_R(np.radians(c.yaw_deg), np.radians(c.pitch_deg)) @ np.array([1.0, 0.0, 0.0])
    R_head_like = look_at_R(fwd)  # columns: forward, left, up
    R = np.stack([-R_head_like[:, 1], -R_head_like[:, 2], R_head_like[:, 0]], axis=1)  # x right, y down, z fwd
    return make_T(R, pos)


class World:
    """The meshes of a scene, built once: static RaycastingScene, subject head and body groups."""

    def __init__(self, scene: Scene):
        self.scene = scene
        self.object_names = [o.name for o in scene.objects]
        owner_index = {n: i for i, n in enumerate(self.object_names)}
        static: list[Part] = room_parts(scene.room.size, scene.room.floor_color, scene.room.wall_color, scene.room.ceiling_color)
        for f in scene.furniture:
            T = make_T(euler_to_R(np.radians(f.yaw_deg)), f.position)
            static += transform_parts(furniture_parts(f.kind, f.size, f.color), T, owner=f"furniture:{f.name}")
        self.object_centres: dict[str, NDArray] = {}
        self.object_sizes: dict[str, NDArray] = {}
        self.object_samples: dict[str, NDArray] = {}
        self.object_vertices: dict[str, NDArray] = {}
        for o in scene.objects:
            local = object_parts(o.cls)
            allv = np.concatenate([np.asarray(p.mesh.vertices) for p in local])
            lo, hi = allv.min(0), allv.max(0)
            T = make_T(euler_to_R(np.radians(o.yaw_deg)), o.position)
            c_local = (lo + hi) / 2
            self.object_centres[o.name] = transform_points(T, c_local[None])[0]
            self.object_sizes[o.name] = hi - lo
            # sample points for line-of-sight tests: the centre and the 8 corners of the box shrunk to 60 %
            corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=np.float64)
            samples = np.concatenate([c_local[None], c_local + 0.3 * corners * (hi - lo)])
            self.object_samples[o.name] = transform_points(T, samples)
            self.object_vertices[o.name] = transform_points(T, allv)  # surface points: where eyes can fixate it
            static += transform_parts(local, T, owner=o.name)
        self.lamp_rows: list[int] = []
        for lamp in scene.lamps:
            p = box(lamp.size, lamp.position, (235, 235, 230))
            p.owner = f"lamp:{lamp.name}"
            self.lamp_rows.append(len(static))
            static.append(p)
        self.poster_rows: list[int] = []
        for pst in scene.posters:
            self.poster_rows.append(len(static))
            static.append(poster_part(pst.image, pst.position, pst.yaw_deg, pst.size))
        self.static = RaycastGroup(static, owner_index)
        # a moving camera's arithmetic (RenderCamera(shell_analytic=True)): the room's six slabs are static rows 0-5,
        # the interior box they bound is convex, so a ray that meets no other part meets the slab face where it
        # leaves that box
        self.room_interior = np.array([[0.0, 0.0, 0.0], scene.room.size], np.float32)
        # the parts that are boxes (furniture, lamps) are met by arithmetic too: (row, centre, axes as columns,
        # half extents); the other parts (objects, posters) are cast, where their axis-aligned boxes (P, 2, 3) project
        self.solid_boxes: list[tuple[int, NDArray, NDArray, NDArray]] = []
        cast_boxes = []
        for row, p in enumerate(static[N_ROOM_SLABS:], N_ROOM_SLABS):
            b = None if p.texture is not None or p.smooth else oriented_box(p.mesh)
            if b is None:
                v = np.asarray(p.mesh.vertices)
                cast_boxes.append([v.min(0), v.max(0)])
            else:
                self.solid_boxes.append((row, *b))
        self.part_boxes = np.array(cast_boxes, np.float64).reshape(-1, 2, 3)
        sign = np.stack(np.meshgrid(*[np.array([-1.0, 1.0])] * 3, indexing="ij"), -1).reshape(8, 3)
        self.solid_corners = np.array([c + (sign * h) @ A.T for _, c, A, h in self.solid_boxes]).reshape(-1, 8, 3)
        # every person's head and body groups, in scene.people() order (pixel codes owner_head(i), owner_body(i));
        # head / body are person 0's, as the one-subject code reads them
        self.people: list[tuple[RaycastGroup, Optional[RaycastGroup]]] = [self._person_groups(p) for p in scene.people()]
        self.head, self.body = self.people[0]
        self._rays: dict[tuple, tuple[NDArray, NDArray]] = {}
        self.lights = Lights(
            scene.ambient,
            np.array([l.position for l in scene.lights], np.float32).reshape(-1, 3),
            np.array([l.intensity for l in scene.lights], np.float32),
        )

    @staticmethod
    def _person_groups(sub) -> tuple[RaycastGroup, Optional[RaycastGroup]]:
        if sub.head == "face":
            head = RaycastGroup(face_head_parts(sub.face.texture, sub.face.hair_color, sub.face.scale))
        else:
            head = RaycastGroup(helmet_parts(sub.balls, sub.ball_radius, sub.body.skin_color))
        body = RaycastGroup(body_parts(sub.head_height, sub.body.shirt_color, sub.body.trousers_color, sub.body.skin_color)) if sub.body.enabled else None
        return head, body

    def camera_rays(self, intr: Intrinsics) -> tuple[NDArray[np.float64], NDArray[np.float32]]:
        """Unit rays (H*W, 3) float64 of a pinhole camera in its own frame, and their z (H*W,) float32; made once
        per intrinsics (a moving camera only rotates them)."""
        key = (intr.width, intr.height, intr.fx, intr.fy, intr.cx, intr.cy)
        if key not in self._rays:
            H, W = intr.height, intr.width
            u = (np.arange(W, dtype=np.float64) - intr.cx) / intr.fx
            v = (np.arange(H, dtype=np.float64) - intr.cy) / intr.fy
            d = np.stack(np.broadcast_arrays(u[None, :], v[:, None], np.ones((H, W))), axis=-1).reshape(-1, 3)
            d /= np.linalg.norm(d, axis=1, keepdims=True)
            if len(self._rays) >= 4:
                self._rays.pop(next(iter(self._rays)))
            self._rays[key] = (d, d[:, 2].astype(np.float32))
        return self._rays[key]

    def lamp_states(self, t: float) -> list[bool]:
        return [any(a <= t < b for a, b in lamp.on_intervals) for lamp in self.scene.lamps]


@dataclass
class RenderOut:
    """One rendered view before the sensor model."""

    radiance: NDArray[np.float32]  # (H, W, 3) linear, 1.0 = white fully lit
    depth: NDArray[np.float32]  # (H, W) metres along the optical axis, 0 = no hit
    cos_incidence: NDArray[np.float32]  # (H, W) |cos| of the angle between ray and surface normal
    owner: NDArray[np.int32]  # (H, W) object index, owner_head(i) / owner_body(i) of person i, or OWNER_NONE
    lamp_share: float  # fraction of pixels showing a lit lamp


class RenderCamera:
    """A pinhole camera fixed in a World, with its static hits cached."""

    def __init__(self, world: World, T_world_camera: NDArray, intr: Intrinsics, *, shell_analytic: bool = False):
        """shell_analytic: meet the room's walls, floor and ceiling and the world's solid boxes by arithmetic, and
        cast only the rays that may meet another part or that the arithmetic cannot call (a moving camera, whose
        static view is made anew every frame: its depth and shading then differ from the cast's at float rounding);
        False casts every ray, as a still camera does once."""
        self.world, self.T_world_camera, self.intr = world, T_world_camera, intr
        d, self.dir_z = world.camera_rays(intr)  # dir_z: depth = t * dir_z for unit rays
        self.dirs = (d @ rotation_T(T_world_camera)).astype(np.float32)  # world frame
        self.origin = T_world_camera[:3, 3].astype(np.float32)
        origins = np.broadcast_to(self.origin, self.dirs.shape)
        g = world.static
        cast = self._parts_mask() if shell_analytic else None
        self.cast_share = 1.0  # the share of rays cast into the static world
        self.cast_mask: Optional[NDArray[np.bool_]] = None  # (H*W,) the rays cast, where not all are
        dc = np.ascontiguousarray(self.dirs.T)  # (3, N): one contiguous column per coordinate
        if cast is None:
            t, row, n, albedo = self._cast_static(origins, self.dirs)
            nc = tuple(n[:, j] for j in range(3))
        else:  # every ray to the slabs (cheaper than picking the rest out), the boxes over them, then the cast rays
            t, row, nc = self._shell_hits(dc, cast)
            if not self._box_hits(dc, t, row, nc, cast):
                cast = np.ones(len(t), bool)  # the camera stands inside a box: cast all
            self.cast_share = float(cast.mean())
            self.cast_mask = cast
            ci = np.flatnonzero(cast)
            di = np.take(self.dirs, ci, axis=0)
            t[ci], row[ci], n, ai = self._cast_static(np.broadcast_to(self.origin, di.shape), di)
            for j in range(3):
                nc[j][ci] = n[:, j]
            albedo = np.take(g.color, row, axis=0)
            albedo[ci] = ai  # a poster's texture
        hit = np.isfinite(t)
        tt = np.where(hit, t, 0)
        rad, cosi = shade_columns(tuple(self.origin[j] + dc[j] * tt for j in range(3)), nc, tuple(dc), albedo, world.lights)
        rad[~hit] = 0
        self.s_t = t
        self.s_rad = rad.astype(np.float32, copy=False)  # float32 already: no copy
        self.s_cos = np.where(hit, cosi, 0).astype(np.float32, copy=False)
        self.s_owner = np.take(g.owner, row)
        self.s_row = row
        self.lamp_masks = [row == r for r in world.lamp_rows]
        self.lamp_radiance = [np.float32(l.radiance) for l in world.scene.lamps]

    def _cast_static(self, origins: NDArray, dirs: NDArray) -> tuple[NDArray, NDArray, NDArray, NDArray]:
        """(t, row, normal, albedo) of rays cast into the static world."""
        g = self.world.static
        if g.textures:  # posters: sample each at the mip level of its own distance
            return g.cast_albedo(origins, dirs, self._poster_texels_per_px())
        t, row, n = g.cast(origins, dirs)
        return t, row, n, g.color[row]

    def _parts_mask(self) -> Optional[NDArray[np.bool_]]:
        """(H*W,) True where a ray may meet a static part that is cast (not a slab nor a solid box: the objects, the
        posters): inside the projection of some such part's bounding box (the convex hull of its 8 projected corners, filled, and widened by 2 pixels all round so
        that no pixel centre inside it is lost to the fill's rounding). None when the arithmetic does not apply: the
        camera is not inside the room's interior box, or a part's box reaches within 5 cm of the image plane (its
        projection is unbounded there)."""
        lo, hi = self.world.room_interior
        if not ((self.origin > lo).all() and (self.origin < hi).all()):
            return None
        W, H = self.intr.width, self.intr.height
        mask = np.zeros((H, W), np.uint8)
        boxes = self.world.part_boxes
        if len(boxes):
            sel = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)])  # the 8 corners' picks
            corners = np.stack([boxes[:, sel[:, 0], 0], boxes[:, sel[:, 1], 1], boxes[:, sel[:, 2], 2]], axis=-1)
            pc = transform_points(invert_T(self.T_world_camera), corners.reshape(-1, 3)).reshape(-1, 8, 3)
            z = pc[..., 2]
            if ((z < 0.05) & ~(z <= 0).all(axis=1, keepdims=True)).any():
                return None
            ahead = pc[~(z <= 0).all(axis=1)]  # a box wholly behind the camera meets no ray (all go forwards, z > 0)
            far = 8 * max(W, H)
            for c in project(ahead.reshape(-1, 3), self.intr).reshape(-1, 8, 2):
                if np.abs(c).max() < far:  # in 1/16 pixel (the fill's shift=4): well inside int32
                    cv2.fillConvexPoly(mask, cv2.convexHull(np.round(c * 16).astype(np.int32)), 1, lineType=cv2.LINE_8, shift=4)
                else:  # a corner far off the image (near the image plane): its bounding rectangle, clipped
                    u0, v0 = np.maximum(np.floor(c.min(0)).astype(np.int64) - 1, 0)
                    u1, v1 = np.minimum(np.ceil(c.max(0)).astype(np.int64) + 2, [W, H])
                    mask[v0:max(v1, v0), u0:max(u1, u0)] = 1
            mask = cv2.dilate(mask, np.ones((5, 5), np.uint8))
        return mask.view(bool).ravel()

    def _box_hits(self, dc: NDArray, t: NDArray, row: NDArray, nc: list, cast: NDArray) -> bool:
        """Meet the world's solid boxes by arithmetic (slab test in each box's frame, over the bounding rectangle of
        its projection), in place: where a box is nearer than t, its row and face normal. A ray whose answer lies
        within BOX_EPS of another (an edge between two faces, a silhouette, a tie with the nearest so far) is
        marked in `cast` instead, so the cast decides it as it would alone. False when the camera is inside a box."""
        W, H = self.intr.width, self.intr.height
        boxes = self.world.solid_boxes
        if not boxes:
            return True
        t2, r2, n2 = t.reshape(H, W), row.reshape(H, W), [c.reshape(H, W) for c in nc]
        d2, amb = dc.reshape(3, H, W), cast.reshape(H, W)
        o = self.T_world_camera[:3, 3]
        pcs = transform_points(invert_T(self.T_world_camera), self.world.solid_corners.reshape(-1, 3)).reshape(-1, 8, 3)
        for (r, c, A, h), pc in zip(boxes, pcs):
            ol = (o - c) @ A
            if (np.abs(ol) < h).all():
                return False
            if (pc[:, 2] <= 0).all():
                continue
            if (pc[:, 2] < 0.05).any():  # reaching the image plane: its projection is unbounded, test every ray
                blk = (slice(0, H), slice(0, W))
            else:
                uv = project(pc, self.intr)
                u0, v0 = np.maximum(np.floor(uv.min(0)).astype(np.int64) - 1, 0)
                u1, v1 = np.minimum(np.ceil(uv.max(0)).astype(np.int64) + 2, [W, H])
                if u0 >= u1 or v0 >= v1:
                    continue
                blk = (slice(v0, v1), slice(u0, u1))
            Af, olf, hf = A.astype(np.float32), ol.astype(np.float32), h.astype(np.float32)
            near, far = [], []
            with np.errstate(divide="ignore", invalid="ignore"):
                for k in range(3):
                    j = np.flatnonzero(np.abs(A[:, k]) > 1e-9)
                    if len(j) == 1:  # an axis-aligned face pair (most furniture): the ray's own component
                        dk = d2[j[0]][blk] if A[j[0], k] > 0 else -d2[j[0]][blk]
                    else:
                        dk = Af[0, k] * d2[0][blk] + Af[1, k] * d2[1][blk] + Af[2, k] * d2[2][blk]
                    ta, tb = (-hf[k] - olf[k]) / dk, (hf[k] - olf[k]) / dk
                    near.append(np.minimum(ta, tb))
                    far.append(np.maximum(ta, tb, out=tb))
            n01 = np.maximum(near[0], near[1])
            tn = np.maximum(n01, near[2])
            tf = np.minimum(np.minimum(far[0], far[1], out=far[0]), far[2], out=far[0])
            tcur = t2[blk]
            eps = BOX_EPS * np.abs(tn)
            close = (tn > 0) & (tn <= tf + eps) & (tn < tcur + eps)
            if not close.any():
                continue
            # the face: the axis of the largest entry; the runner-up's entry, for the edge test
            k2 = near[2] > n01
            k1 = ~k2 & (near[1] > near[0])
            second = np.where(k2, n01, np.where(k1, np.maximum(near[0], near[2]), np.maximum(near[1], near[2])))
            unsure = close & ((np.abs(tf - tn) <= eps) | (tn - second <= eps) | (np.abs(tcur - tn) <= eps))
            hit = close & ~unsure & (tn < tcur)
            amb[blk] |= unsure
            if not hit.any():
                continue
            tcur[hit] = tn[hit]
            r2[blk][hit] = r
            face = np.where(k2[hit], 2, k1[hit].astype(np.int64))
            for j in range(3):
                n2[j][blk][hit] = Af[j][face]
        return True

    def _shell_hits(self, dc: NDArray, cast: NDArray) -> tuple[NDArray, NDArray, list]:
        """(t, row, normal as 3 columns) of rays (unit dirs as (3, N) columns) from the camera (inside the room's
        interior box) to the slab face where they leave the box: the nearest of the three axis planes ahead of each
        ray, each axis' exit the larger of its two planes' distances (a ray along a plane: -inf and inf, never it).
        The cast's axis-aligned faces have exactly these unit normals, up to a sign shade() flips anyway. A ray
        into a corner of the room (two planes within BOX_EPS) is marked in `cast`. SHADE_CHUNK rays at a time."""
        N = dc.shape[1]
        t, row, nc = np.empty(N, np.float32), np.empty(N, np.int64), [np.empty(N, np.float32) for _ in range(3)]
        lo, hi = self.world.room_interior
        for c0 in range(0, N, SHADE_CHUNK):
            sl = slice(c0, c0 + SHADE_CHUNK)
            ta = []
            with np.errstate(divide="ignore", invalid="ignore"):
                for a in range(3):
                    ta.append(np.maximum((lo[a] - self.origin[a]) / dc[a, sl], (hi[a] - self.origin[a]) / dc[a, sl]))
            t01 = np.minimum(ta[0], ta[1])
            np.minimum(t01, ta[2], out=t[sl])
            # the axis of the nearest plane (np.argmin's pick, the first of equals), its slab by the ray's side
            y_first, z_first = ta[1] < ta[0], ta[2] < t01
            second = np.where(z_first, t01, np.minimum(np.maximum(ta[0], ta[1]), ta[2]))
            cast[sl] |= second - t[sl] <= BOX_EPS * t[sl]
            x_first = ~(y_first | z_first)
            y_first &= ~z_first
            row[sl] = np.where(z_first, np.where(dc[2, sl] > 0, _SLAB_ROW[2, 1], _SLAB_ROW[2, 0]),
                               np.where(y_first, np.where(dc[1, sl] > 0, _SLAB_ROW[1, 1], _SLAB_ROW[1, 0]),
                                        np.where(dc[0, sl] > 0, _SLAB_ROW[0, 1], _SLAB_ROW[0, 0])))
            for j, m in enumerate((x_first, y_first, z_first)):
                nc[j][sl] = m
        return t, row, nc

    def _roi(self, group: RaycastGroup, T_world_group: NDArray) -> NDArray[np.int64]:
        """Flat pixel indices inside the projection of the group's bounding box (all pixels if it straddles the camera)."""
        lo, hi = group.aabb
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
        pc = transform_points(invert_T(self.T_world_camera) @ T_world_group, corners)
        W, H = self.intr.width, self.intr.height
        if (pc[:, 2] < 0.05).any():
            if (pc[:, 2] < 0.05).all():
                return np.zeros(0, np.int64)
            return np.arange(W * H)
        u, v = project(pc, self.intr).T  # every corner is in front (z >= 0.05)
        u0, u1 = int(max(np.floor(u.min()) - 1, 0)), int(min(np.ceil(u.max()) + 2, W))
        v0, v1 = int(max(np.floor(v.min()) - 1, 0)), int(min(np.ceil(v.max()) + 2, H))
        if u0 >= u1 or v0 >= v1:
            return np.zeros(0, np.int64)
        vv, uu = np.mgrid[v0:v1, u0:u1]
        return (vv * W + uu).ravel()

    def _poster_texels_per_px(self) -> dict[int, float]:
        out = {}
        for row, pst in zip(self.world.poster_rows, self.world.scene.posters):
            z = max(float(transform_points(invert_T(self.T_world_camera), np.asarray(pst.position, dtype=np.float64)[None])[0, 2]), 0.05)
            out[row] = self.world.static.textures[row][0][0].shape[1] * z / (pst.size[0] * self.intr.fx)
        return out

    def _texels_per_px(self, g: RaycastGroup, T_world_group: NDArray) -> float:
        """Texels of a full-resolution face texture per image pixel at the group's distance: the
        texture spans FACE_TEXTURE_SPAN metres of face across its width."""
        z = max(float(transform_points(invert_T(self.T_world_camera), T_world_group[:3, 3][None])[0, 2]), 0.05)
        texels = max(p[0].shape[1] for p, _ in g.textures.values())
        return texels * z / (FACE_TEXTURE_SPAN * self.intr.fx)

    def render(self, state: Union[None, HeadState, Sequence[Optional[HeadState]]], lamp_on: list[bool]) -> RenderOut:
        """The view with the people where `state` puts them: one HeadState (person 0 alone, as one-subject scenes
        have it), or one per person of world.people (None: that person is not in the scene now), or None."""
        w = self.world
        H, W = self.intr.height, self.intr.width
        t = self.s_t.copy()
        rad = self.s_rad.copy()
        cosi = self.s_cos.copy()
        owner = self.s_owner.copy()
        lamp_px = 0
        for m, on, L in zip(self.lamp_masks, lamp_on, self.lamp_radiance):
            if on:
                rad[m] = L
                lamp_px += int(m.sum())
        states = [state] if state is None or isinstance(state, HeadState) else list(state)
        groups = []
        for i, (st, (head, body)) in enumerate(zip(states, w.people)):
            if st is None:
                continue
            groups.append((head, st.T_world_head, owner_head(i)))
            if body is not None:
                groups.append((body, st.T_world_body, owner_body(i)))
        if groups:  # each group's nearer hits overwrite what lies behind: people occlude each other and the room
            for g, T, code in groups:
                idx = self._roi(g, T)
                if len(idx) == 0:
                    continue
                R, p = T[:3, :3].astype(np.float32), T[:3, 3].astype(np.float32)
                d_world = self.dirs[idx]
                o_local = np.broadcast_to((self.origin - p) @ R, (len(idx), 3))
                if g.textures:
                    gt, grow, gn, albedo = g.cast_albedo(o_local, d_world @ R, self._texels_per_px(g, T))
                else:
                    gt, grow, gn = g.cast(o_local, d_world @ R)
                    albedo = g.color[grow]
                closer = gt < t[idx]
                if not closer.any():
                    continue
                sel = idx[closer]
                tt = gt[closer]
                pts = self.origin + d_world[closer] * tt[:, None]
                n_world = gn[closer] @ np.ascontiguousarray(R.T)  # not the transposed view: see rotation_T
                r, c = shade(pts, n_world, d_world[closer], albedo[closer], w.lights)
                t[sel], rad[sel], cosi[sel], owner[sel] = tt, r, c, code
        if lamp_px:
            lit = np.zeros(H * W, bool)
            for m, on in zip(self.lamp_masks, lamp_on):
                if on:
                    lit |= m
            lamp_share = float((lit & (owner >= OWNER_NONE)).mean())  # a person may cover the lamp
        else:
            lamp_share = 0.0
        hit = np.isfinite(t)
        depth = np.where(hit, t * self.dir_z, 0).astype(np.float32)
        return RenderOut(rad.reshape(H, W, 3), depth.reshape(H, W), cosi.reshape(H, W), owner.reshape(H, W), lamp_share)


def render_object_crop(
    cls: str,
    *,
    size: tuple[int, int] = (96, 96),
    distance: float = 0.6,
    azimuth_deg: float = 0.0,
    elevation_deg: float = 20.0,
    hfov_deg: float = 30.0,
    yaw_deg: float = 0.0,
    light_dir: tuple[float, float, float] = (0.4, 0.3, 1.0),
    ambient: float = 0.35,
    diffuse: float = 0.7,
    background=(128, 128, 128),
) -> NDArray[np.uint8]:
    """An RGB image (H, W, 3) uint8 of one object alone, seen from a viewpoint round it.

    cls: an object class (hpt4m.sim.scene.OBJECT_CLASSES). The camera sits `distance` metres from the
    object's bounding-box centre at `azimuth_deg` (0 = in front, on the object's +x side) and
    `elevation_deg` above it, looking at the centre. `light_dir` is a directional light (world, z up);
    `background` is an RGB colour or an (H, W, 3) uint8 image. size = (width, height).
    """
    parts = transform_parts(object_parts(cls), make_T(euler_to_R(np.radians(yaw_deg)), np.zeros(3)))
    g = RaycastGroup(parts)
    centre = g.aabb.mean(0)
    az, el = np.radians(azimuth_deg), np.radians(elevation_deg)
    cam = centre + distance * np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    Rh = look_at_R(centre - cam)
    R = np.stack([-Rh[:, 1], -Rh[:, 2], Rh[:, 0]], axis=1)
    W, H = size
    intr = Intrinsics.from_fov(W, H, hfov_deg)
    u = (np.arange(W) - intr.cx) / intr.fx
    v = (np.arange(H) - intr.cy) / intr.fy
    d = np.stack(np.broadcast_arrays(u[None, :], v[:, None], np.ones((H, W))), axis=-1).reshape(-1, 3)
    d = (d / np.linalg.norm(d, axis=1, keepdims=True)) @ R.T
    o = np.broadcast_to(cam, d.shape)
    t, row, n = g.cast(o, d)
    hit = np.isfinite(t)
    L = np.asarray(light_dir, np.float32)
    L = L / np.linalg.norm(L)
    nf = n * np.where((n * d).sum(1) > 0, -1.0, 1.0)[:, None]
    k = ambient + diffuse * np.maximum(nf @ L, 0)
    img = np.clip(g.color[row] * k[:, None] * 255, 0, 255).reshape(H, W, 3)
    bg = np.asarray(background, dtype=np.float64)
    bg = np.broadcast_to(bg if bg.ndim == 3 else bg.reshape(1, 1, 3), (H, W, 3))
    out = np.where(hit.reshape(H, W, 1), img, bg)
    return out.astype(np.uint8)
