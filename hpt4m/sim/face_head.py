"""The helmet-free subject's head: MediaPipe's canonical face mesh textured with a real face, on a skull.

The canonical mesh (static/sim/face/, Apache-2.0, from google-ai-edge/mediapipe) is in centimetres
with x to the subject's left, y up, z out of the face; it is placed in the project's head frame
(x forward, y left, z up, origin at the head centre) by FACE_OFFSET, so vertex i is where landmark i
of MediaPipe's landmark model lies on the simulated subject (face_landmarks_head()). The sides and
back are a skull ellipsoid pulled in behind the face, with skin below a hairline and hair above, and
two ears. The face texture is a baked PNG (hpt4m.sim.face_bake) with a provenance card beside it.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np
import open3d as o3d
from numpy.typing import NDArray

from ..config import STATIC_DIR
from ..errors import SceneError
from .meshes import Part, _finish, ellipsoid, rgb

FACE_DIR = STATIC_DIR / "sim" / "face"
MESH_FILE = STATIC_DIR / "models" / "face" / "geometry_pipeline_metadata_landmarks.pbtxt"  # shipped once, with the face models
FACE_OFFSET = np.array([0.030, 0.0, -0.020])  # canonical origin in the head frame: nose tip 10.6 cm ahead of the centre
SKULL_RADII = (0.100, 0.080, 0.118)
SKULL_CENTRE = (-0.010, 0.0, 0.0)
SKULL_INSET = 0.006  # the skull stays this far behind the face surface
# hairline height (head frame z) as a function of x: low at the back, above the ears, the forehead in front
HAIRLINE_X = (-0.06, -0.01, 0.02, 0.2)
HAIRLINE_Z = (-0.07, 0.03, 0.058, 0.058)


@dataclass(frozen=True)
class CanonicalFaceMesh:
    vertices: NDArray[np.float64]  # (468, 3) centimetres, canonical axes
    uv: NDArray[np.float64]  # (468, 2) texture coordinates, v down
    triangles: NDArray[np.int64]  # (898, 3)


@lru_cache(maxsize=1)
def canonical_face_mesh() -> CanonicalFaceMesh:
    """The canonical mesh from the pbtxt's vertex buffer (x y z u v) and index buffer."""
    text = MESH_FILE.read_text()
    vb = np.array(re.findall(r"vertex_buffer:\s*([-\d.eE+]+)", text), dtype=np.float64).reshape(-1, 5)
    ib = np.array(re.findall(r"index_buffer:\s*(\d+)", text), dtype=np.int64).reshape(-1, 3)
    return CanonicalFaceMesh(vb[:, :3], vb[:, 3:5], ib)


def canonical_to_head(v_cm: NDArray, scale=(1.0, 1.0, 1.0)) -> NDArray[np.float64]:
    """Canonical-mesh points (N, 3) cm -> head frame metres: a rotation (no reflection), the subject's
    face `scale` along head x (depth), y (width), z (height) about the canonical origin, FACE_OFFSET."""
    v = np.asarray(v_cm, dtype=np.float64) / 100.0
    return np.stack([v[:, 2], v[:, 0], v[:, 1]], axis=1) * np.asarray(scale, dtype=np.float64) + FACE_OFFSET


def face_landmarks_head(scale=(1.0, 1.0, 1.0)) -> NDArray[np.float64]:
    """(468, 3) where the simulated subject's landmarks lie in the head frame, metres (landmark i =
    vertex i); pass the scene's subject.face.scale."""
    return canonical_to_head(canonical_face_mesh().vertices, scale)


@dataclass(frozen=True)
class FaceTexture:
    name: str
    image: NDArray[np.uint8]  # (S, S, 3) RGB in the canonical mesh's UV space
    skin_rgb: tuple[int, int, int]  # the face's measured skin tone, for the rest of the head


def check_face_texture(name: str, key: str = "subject.face.texture") -> None:
    """SceneError naming `key` unless static/sim/face/NAME.png and its provenance card NAME.json exist."""
    if not isinstance(name, str) or not (FACE_DIR / f"{name}.png").is_file() or not (FACE_DIR / f"{name}.json").is_file():
        have = sorted(p.stem for p in FACE_DIR.glob("*.png"))
        raise SceneError(f"{key}: no baked face {name!r} in {FACE_DIR}; baked faces: {', '.join(have) or 'none'}")


@lru_cache(maxsize=4)
def face_texture(name: str) -> FaceTexture:
    """static/sim/face/NAME.png and its provenance card NAME.json."""
    check_face_texture(name)
    png, card = FACE_DIR / f"{name}.png", FACE_DIR / f"{name}.json"
    bgr = cv2.imread(str(png), cv2.IMREAD_COLOR)
    meta = json.loads(card.read_text())
    return FaceTexture(name, cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), tuple(meta["skin_rgb"]))


def poster_part(image: str, position, yaw_deg: float, size) -> Part:
    """A flat textured rectangle in the world: the picture faces yaw_deg, its top edge up."""
    w, h = size
    local = np.array([[0, -w / 2, h / 2], [0, w / 2, h / 2], [0, w / 2, -h / 2], [0, -w / 2, -h / 2]], dtype=np.float64)
    a = np.radians(yaw_deg)
    R = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    tri = np.array([[0, 2, 1], [0, 3, 2]], dtype=np.int32)
    uv = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=np.float32)
    mesh = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(local @ R.T + np.asarray(position, dtype=np.float64)),
                                     o3d.utility.Vector3iVector(tri))
    return Part(_finish(mesh), rgb(face_texture(image).skin_rgb), texture=face_texture(image).image, tri_uv=uv[tri])


def _face_mesh(scale) -> o3d.geometry.TriangleMesh:
    m = canonical_face_mesh()
    mesh = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(canonical_to_head(m.vertices, scale)),
                                     o3d.utility.Vector3iVector(m.triangles.astype(np.int32)))
    return _finish(mesh)


def _skull_behind_face(face: o3d.geometry.TriangleMesh) -> o3d.geometry.TriangleMesh:
    """A skull ellipsoid whose vertices in front of the face are pulled in to SKULL_INSET behind it."""
    skull = ellipsoid(SKULL_RADII, SKULL_CENTRE, (0, 0, 0), resolution=64).mesh  # fine enough for a smooth hairline
    v = np.asarray(skull.vertices).copy()
    rs = o3d.t.geometry.RaycastingScene()
    rs.add_triangles(o3d.t.geometry.TriangleMesh.from_legacy(face))
    r = np.linalg.norm(v, axis=1)
    d = v / r[:, None]
    t = rs.cast_rays(o3d.core.Tensor(np.concatenate([np.zeros_like(d), d], 1).astype(np.float32)))["t_hit"].numpy()
    inside = np.isfinite(t) & (t - SKULL_INSET < r)
    v[inside] = d[inside] * (t[inside, None] - SKULL_INSET)
    skull.vertices = o3d.utility.Vector3dVector(v)
    return _finish(skull)


def _split(mesh: o3d.geometry.TriangleMesh, keep: NDArray[bool]) -> o3d.geometry.TriangleMesh:
    m = o3d.geometry.TriangleMesh(mesh)
    m.remove_triangles_by_mask(~keep)
    m.remove_unreferenced_vertices()
    return _finish(m)


def face_head_parts(texture_name: str, hair_color, scale=(1.0, 1.0, 1.0)) -> list[Part]:
    """Textured face (the canonical mesh scaled by `scale`), skull (skin and hair) and ears in the head frame."""
    tex = face_texture(texture_name)
    skin = rgb(tex.skin_rgb)
    face = _face_mesh(scale)
    m = canonical_face_mesh()
    face_part = Part(face, skin, smooth=True, texture=tex.image, tri_uv=m.uv[m.triangles].astype(np.float32))
    skull = _skull_behind_face(face)
    c = np.asarray(skull.vertices)[np.asarray(skull.triangles)].mean(axis=1)
    hair = c[:, 2] > np.interp(c[:, 0], HAIRLINE_X, HAIRLINE_Z)
    parts = [face_part, Part(_split(skull, ~hair), skin, smooth=True), Part(_split(skull, hair), rgb(hair_color), smooth=True)]
    for side in (1, -1):
        parts.append(ellipsoid((0.014, 0.009, 0.030), (-0.012, side * 0.079, -0.005), tex.skin_rgb, resolution=12))
    return parts
