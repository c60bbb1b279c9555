"""A textured face render for the face tracker's tests: the canonical face mesh, coloured from a real portrait
through that portrait's own landmarks, on a head-sized ellipsoid in front of a wall; ray cast with Open3D.

Each mesh vertex is a landmark, so a pixel hitting triangle (a, b, c) at barycentric (w0, w1, w2) takes the
portrait's colour at w0 * uv_a + w1 * uv_b + w2 * uv_c (uv: the portrait's landmarks).
"""

from __future__ import annotations

import cv2
import numpy as np
import open3d as o3d

from hpt4m.geometry import make_T, transform_points
from hpt4m.tracking.face.fit import R_FACE_HEAD
from hpt4m.tracking.face.models import canonical_face
from hpt4m.types import Frame, Intrinsics

def portrait(name: str = "obama") -> np.ndarray:
    from ...paths import REAL

    p = REAL / "faces" / f"{name}.jpg"
    img = cv2.imread(str(p))
    if img is None:
        import pytest

        pytest.skip(f"portrait {p} not available")
    return cv2.cvtColor(img, cv2.COLOR_BGR2RGB)


def portrait_landmarks(rgb: np.ndarray) -> np.ndarray:
    from hpt4m.tracking.face.detector import FaceDetector
    from hpt4m.tracking.face.landmarks import LandmarkModel, roi_from_detection, roi_from_landmarks

    face = FaceDetector("full").detect(rgb)[0]
    lm = LandmarkModel()
    first = lm.run(rgb, roi_from_detection(face))
    return lm.run(rgb, roi_from_landmarks(first.uv)).uv


class FaceScene:
    """Renders the textured face at a head pose T_camera_head (head frame: x forward, y left, z up)."""

    def __init__(self, rgb: np.ndarray, uv: np.ndarray, head_centre_face=(0.0, 0.020, -0.030), scale: float = 1.0,
                 intr: Intrinsics | None = None, wall: float | None = 2.5) -> None:
        self.face = canonical_face()
        self.rgb, self.uv = rgb, uv
        self.intr = intr or Intrinsics.from_fov(640, 480, 60.0)
        self.scale = scale
        self.wall = wall
        # the face in the head frame: v_head = R_FACE_HEAD^T (s v_face - s c)
        c = scale * np.asarray(head_centre_face)
        self.face_head = (scale * self.face.vertices - c) @ R_FACE_HEAD
        self.T_head_face = make_T(R_FACE_HEAD.T, -R_FACE_HEAD.T @ c)
        # a head behind the face (ellipsoid), so that depth round the face is a head, not the wall
        e = o3d.geometry.TriangleMesh.create_sphere(radius=1.0, resolution=24)
        self.head_vertices = np.asarray(e.vertices) * np.array([0.085, 0.075, 0.10]) * scale + np.array([-0.01, 0, 0.01]) * scale
        self.head_triangles = np.asarray(e.triangles)
        # shoulders and chest below the head (they turn with it)
        self.body_vertices = np.asarray(e.vertices) * np.array([0.12, 0.22, 0.16]) + np.array([-0.02, 0, -0.36])

    def render(self, T_camera_head: np.ndarray, t: float = 0.0, index: int = 0) -> Frame:
        intr = self.intr
        scene = o3d.t.geometry.RaycastingScene()
        face_cam = transform_points(T_camera_head, self.face_head).astype(np.float32)
        scene.add_triangles(face_cam, self.face.triangles.astype(np.uint32))
        scene.add_triangles(transform_points(T_camera_head, self.head_vertices).astype(np.float32), self.head_triangles.astype(np.uint32))
        scene.add_triangles(transform_points(T_camera_head, self.body_vertices).astype(np.float32), self.head_triangles.astype(np.uint32))
        if self.wall is not None:
            w = self.wall
            quad = np.array([[-5, -5, w], [5, -5, w], [5, 5, w], [-5, 5, w]], np.float32)
            scene.add_triangles(quad, np.array([[0, 1, 2], [0, 2, 3]], np.uint32))
        uu, vv = np.meshgrid(np.arange(intr.width), np.arange(intr.height))
        d = np.stack([(uu - intr.cx) / intr.fx, (vv - intr.cy) / intr.fy, np.ones_like(uu, float)], -1)
        rays = np.concatenate([np.zeros_like(d), d], -1).reshape(-1, 6).astype(np.float32)
        hit = scene.cast_rays(o3d.core.Tensor(rays))
        t_hit = hit["t_hit"].numpy().reshape(intr.height, intr.width)
        geom = hit["geometry_ids"].numpy().reshape(intr.height, intr.width)
        prim = hit["primitive_ids"].numpy().reshape(intr.height, intr.width)
        bary = hit["primitive_uvs"].numpy().reshape(intr.height, intr.width, 2)
        depth = np.where(np.isfinite(t_hit), t_hit, 0).astype(np.float32)  # ray z component is 1: t is depth
        color = np.zeros((intr.height, intr.width, 3), np.uint8)
        color[:] = (120, 130, 140)  # wall
        head = geom == 1
        color[head] = (150, 110, 90)  # skin / hair of the head
        color[geom == 2] = (60, 70, 120)  # shirt
        on_face = geom == 0
        tri = self.face.triangles[prim[on_face]]
        b1, b2 = bary[on_face, 0:1], bary[on_face, 1:2]
        src = (1 - b1 - b2) * self.uv[tri[:, 0]] + b1 * self.uv[tri[:, 1]] + b2 * self.uv[tri[:, 2]]
        sx = np.clip(src[:, 0], 0, self.rgb.shape[1] - 1).astype(np.float32)
        sy = np.clip(src[:, 1], 0, self.rgb.shape[0] - 1).astype(np.float32)
        color[on_face] = cv2.remap(self.rgb, sx[:, None], sy[:, None], cv2.INTER_LINEAR)[:, 0]
        return Frame(color=color, depth=depth, intrinsics=intr, timestamp=t, index=index)


def pose(yaw_deg: float = 0.0, pitch_deg: float = 0.0, distance: float = 0.8, roll_deg: float = 0.0) -> np.ndarray:
    """T_camera_head: the head `distance` in front of the camera, facing it, then turned by yaw (left +), pitch (down +)."""
    from hpt4m.geometry import euler_to_R

    facing = np.stack([[0, 0, -1.0], [1.0, 0, 0], [0, -1.0, 0]], axis=1)  # head x -> camera -z, y -> +x, z -> -y
    R = facing @ euler_to_R(np.radians(yaw_deg), np.radians(pitch_deg), np.radians(roll_deg))
    return make_T(R, np.array([0.0, 0.0, distance]))
