"""The ArUco tracker on a marker warped into an image at a known pose, on a flat depth plane."""

from __future__ import annotations

import cv2
import numpy as np

from hpt4m.config import load_config
from hpt4m.geometry import euler_to_R, make_T, rotation_angle, transform_points
from hpt4m.tracking import make_tracker
from hpt4m.tracking.aruco import marker_corners_head
from hpt4m.types import Frame, Intrinsics
from tests.helpers import R_CAM_WORLD


def render_marker_frame(T_camera_head, cfg, intr: Intrinsics, ts: float = 0.0) -> Frame:
    m = cfg.aruco.markers[0]
    L = cfg.aruco.marker_length
    side = 200
    border = side // 4  # white quiet zone round the black square
    img = cv2.aruco.generateImageMarker(cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, cfg.aruco.dictionary)), m["id"], side)
    img = cv2.copyMakeBorder(img, border, border, border, border, cv2.BORDER_CONSTANT, value=255)
    full = L * (side + 2 * border) / side
    corners_head = marker_corners_head(m["position"], m["yaw_deg"], full)
    corners_cam = transform_points(T_camera_head, corners_head)
    uv = corners_cam[:, :2] / corners_cam[:, 2:] * [intr.fx, intr.fy] + [intr.cx, intr.cy]
    n = img.shape[0] - 1
    H = cv2.getPerspectiveTransform(np.float32([[0, 0], [n, 0], [n, n], [0, n]]), np.float32(uv))
    gray = cv2.warpPerspective(img, H, (intr.width, intr.height), flags=cv2.INTER_LINEAR, borderValue=90)
    # depth: the marker's plane where the marker is, a wall at 3 m elsewhere
    normal = np.cross(corners_cam[1] - corners_cam[0], corners_cam[3] - corners_cam[0])
    normal /= np.linalg.norm(normal)
    u, v = np.meshgrid(np.arange(intr.width), np.arange(intr.height))
    rays = np.stack([(u - intr.cx) / intr.fx, (v - intr.cy) / intr.fy, np.ones(u.shape)], -1)
    s = (corners_cam[0] @ normal) / (rays @ normal)
    inside = cv2.warpPerspective(np.full(img.shape, 255, np.uint8), H, (intr.width, intr.height)) > 0
    depth = np.where(inside, s, 3.0).astype(np.float32)
    color = np.repeat(gray[..., None], 3, axis=2)
    return Frame(color=color, depth=depth, intrinsics=intr, timestamp=ts, index=0)


def test_aruco_recovers_known_pose():
    cfg = load_config(overrides={"tracker": {"kind": "aruco"}}).tracker
    intr = Intrinsics.from_fov(640, 480, 58.0)
    tr = make_tracker(cfg)
    for k, yaw in enumerate([180.0, 160.0, 200.0]):  # facing the camera, turned either way
        T = make_T(R_CAM_WORLD @ euler_to_R(np.radians(yaw), np.radians(5.0)), [0.05, -0.05, 1.2])
        tr.reset()
        r = tr.update(render_marker_frame(T, cfg, intr, ts=k))
        assert r.pose is not None, r.reason
        assert np.degrees(rotation_angle(r.pose.T_camera_head[:3, :3], T[:3, :3])) < 3.0
        assert np.linalg.norm(r.pose.position - T[:3, 3]) < 0.02
        assert r.pose.support == 1


def test_aruco_no_marker_gives_reason():
    cfg = load_config(overrides={"tracker": {"kind": "aruco"}}).tracker
    intr = Intrinsics.from_fov(320, 240, 58.0)
    f = Frame(color=np.full((240, 320, 3), 128, np.uint8), depth=np.ones((240, 320), np.float32), intrinsics=intr, timestamp=0.0, index=0)
    r = make_tracker(cfg).update(f)
    assert r.pose is None and "marker" in r.reason
