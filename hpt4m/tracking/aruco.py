"""Head pose from ArUco markers on the helmet or on head-worn glasses (thesis 4.3.2), via cv2.aruco.

Every configured marker has a pose in the head frame: its centre, and the heading of its outward
normal about head z (0 = facing forward). The marker's own frame is OpenCV's (x right, y up as
seen from the front, z out of the face). All detected markers' corners go into one PnP solve for
T_camera_head; the depth image then corrects the translation (a small marker's PnP distance is
poor, the depth camera's is not). The same One-Euro filter as the helmet tracker smooths the pose.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Optional

import cv2
import numpy as np
from numpy.typing import NDArray

from ..config import TrackerConfig
from ..errors import ConfigError
from .aruco_config import ArucoTrackerConfig
from ..geometry import rot_z, transform_points, unproject_pixels
from ..types import Frame, HeadPose, TrackResult
from .base import Tracker
from .filter import PoseFilter

# marker frame -> head frame for a marker facing forward: marker x = head y... as seen from the
# front the viewer's right is the head's left (+y), up is +z, and the face normal is +x.
_R_HEAD_MARKER_FRONT = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


def marker_corners_head(position, yaw_deg: float, length: float) -> NDArray[np.float64]:
    """(4, 3) corners of one marker in the head frame, in cv2.aruco's order (TL, TR, BR, BL)."""
    h = length / 2.0
    local = np.array([[-h, h, 0.0], [h, h, 0.0], [h, -h, 0.0], [-h, -h, 0.0]])
    R = rot_z(np.radians(yaw_deg)) @ _R_HEAD_MARKER_FRONT
    return local @ R.T + np.asarray(position, dtype=np.float64)


def aruco_dictionary(name: str):
    """cv2.aruco predefined dictionary by name (e.g. DICT_4X4_50); ConfigError when unknown."""
    code = getattr(cv2.aruco, name, None)
    if not name.startswith("DICT_") or code is None:
        known = ", ".join(n for n in dir(cv2.aruco) if n.startswith("DICT_"))
        raise ConfigError(f"tracker.aruco.dictionary: unknown ArUco dictionary {name!r}; known: {known}")
    return cv2.aruco.getPredefinedDictionary(code)


@dataclass
class ArucoDetail:
    """What the ArUco tracker saw in one frame: the configured markers found, and the fit's reprojection error."""

    corners_px: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 4, 2)))  # (N, 4, 2) (u, v), TL TR BR BL
    ids: list[int] = field(default_factory=list)  # marker id per row of corners_px
    reprojection_px: Optional[float] = None  # RMS reprojection error of the PnP fit, pixels

    def status_lines(self) -> list[str]:
        if not self.ids:
            return ["ArUco: no configured marker found"]
        err = "" if self.reprojection_px is None else f" · reprojection {self.reprojection_px:.2f} px"
        return [f"ArUco: marker{'' if len(self.ids) == 1 else 's'} {', '.join(map(str, self.ids))}{err}"]

    def draw(self, image_rgb: NDArray[np.uint8]) -> NDArray[np.uint8]:
        """Each found marker's outline (green, its first corner marked) and id, drawn in place."""
        for quad, i in zip(self.corners_px, self.ids):
            q = np.round(quad).astype(np.int32)
            cv2.polylines(image_rgb, [q.reshape(-1, 1, 2)], True, (0, 255, 0), 1, cv2.LINE_AA)
            cv2.circle(image_rgb, (int(q[0, 0]), int(q[0, 1])), 3, (255, 0, 0), -1)
            at = (int(q[:, 0].max()) + 3, int(q[:, 1].mean()))
            for color, thick in (((0, 0, 0), 3), ((255, 255, 255), 1)):  # outlined: readable on the white quiet zone
                cv2.putText(image_rgb, f"id {i}", at, cv2.FONT_HERSHEY_SIMPLEX, 0.4, color, thick, cv2.LINE_AA)
        return image_rgb


class ArucoTracker(Tracker):
    """ArUco-marker head tracker behind the same interface as the helmet tracker."""

    def __init__(self, tracker_cfg: TrackerConfig) -> None:
        cfg = self.cfg = tracker_cfg.aruco
        self.limits = tracker_cfg.limits
        self.use_filter = tracker_cfg.filter.enabled
        self.dictionary = aruco_dictionary(cfg.dictionary)
        params = cv2.aruco.DetectorParameters()
        params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
        self.detector = cv2.aruco.ArucoDetector(self.dictionary, params)
        self.markers: dict[int, NDArray[np.float64]] = {}
        for i, m in enumerate(cfg.markers):
            try:
                self.markers[int(m["id"])] = marker_corners_head(m["position"], float(m.get("yaw_deg", 0.0)), cfg.marker_length)
            except (KeyError, TypeError, ValueError) as e:
                raise ConfigError(f"tracker.aruco.markers[{i}]: expected {{id, position: [x, y, z], yaw_deg}}, got {m!r} ({e})") from None
        self.filter = PoseFilter.from_config(tracker_cfg.filter)
        self.reset()

    def reset(self) -> None:
        self.filter.reset()
        self.last_ts: Optional[float] = None

    def update(self, frame: Frame) -> TrackResult:
        t0 = time.perf_counter()
        gray = cv2.cvtColor(frame.color, cv2.COLOR_RGB2GRAY)
        corners, ids, _ = self.detector.detectMarkers(gray)
        timings = {"detect": (time.perf_counter() - t0) * 1e3}
        obj, img, ids_used = [], [], []
        if ids is not None:
            for c, i in zip(corners, ids.reshape(-1)):
                if int(i) in self.markers:
                    obj.append(self.markers[int(i)])
                    img.append(c.reshape(4, 2))
                    ids_used.append(int(i))
        if not obj:
            return TrackResult(pose=None, reason="no ArUco marker in view", detail=ArucoDetail(), timings_ms=timings)
        K = frame.intrinsics.K
        objp = np.concatenate(obj).astype(np.float64)
        imgp = np.concatenate(img).astype(np.float64)
        # IPPE on the largest marker, then all corners together
        big = int(np.argmax([cv2.contourArea(q.astype(np.float32)) for q in img]))
        ok, rvec, tvec = cv2.solvePnP(obj[big], img[big].astype(np.float64), K, None, flags=cv2.SOLVEPNP_IPPE)
        if not ok:
            return TrackResult(pose=None, reason="PnP failed on the ArUco markers",
                               detail=ArucoDetail(np.array(img, dtype=np.float64), ids_used), timings_ms=timings)
        if len(obj) > 1:
            ok, rvec, tvec = cv2.solvePnP(objp, imgp, K, None, rvec, tvec, useExtrinsicGuess=True, flags=cv2.SOLVEPNP_ITERATIVE)
        R = cv2.Rodrigues(rvec)[0]
        t = tvec.reshape(3)
        proj = cv2.projectPoints(objp, rvec, tvec, K, None)[0].reshape(-1, 2)
        reproj = float(np.sqrt(((proj - imgp) ** 2).sum(1).mean()))
        T = np.eye(4)
        T[:3, :3] = R
        T[:3, 3] = t
        # depth correction of the tilt: a near-frontal marker's PnP normal is poorly conditioned,
        # the plane fitted to the depth inside the largest marker is not
        n_depth = _plane_normal(frame, img[big])
        if n_depth is not None:
            o = obj[big]
            n_head = np.cross(o[1] - o[0], o[3] - o[0])
            n_pnp = R @ (n_head / np.linalg.norm(n_head))
            if n_depth @ n_pnp < 0:
                n_depth = -n_depth
            axis = np.cross(n_pnp, n_depth)
            ang = float(np.arctan2(np.linalg.norm(axis), n_pnp @ n_depth))
            if 1e-6 < ang < np.radians(25.0):
                R = cv2.Rodrigues(axis / np.linalg.norm(axis) * ang)[0] @ R
                # keep the marker centre where PnP put it
                c_head = o.mean(0)
                t = (T[:3, :3] @ c_head + t) - R @ c_head
                T[:3, :3] = R
                T[:3, 3] = t
        # depth correction: move the pose so the markers' centres sit on the measured depth
        shifts = []
        for o, q in zip(obj, img):
            c_pnp = transform_points(T, o.mean(0)[None])[0]
            poly = np.zeros(frame.shape, dtype=np.uint8)
            cv2.fillConvexPoly(poly, q.astype(np.int32), 1)
            z = frame.depth[poly > 0]
            z = z[np.isfinite(z) & (z > 0)]
            if len(z) >= 5:
                zc = float(np.median(z))
                shifts.append(c_pnp * (zc / c_pnp[2] - 1.0))  # along the ray through the marker centre
        if shifts:
            T[:3, 3] += np.mean(shifts, axis=0)
        ts = frame.timestamp
        if self.last_ts is None or ts - self.last_ts > self.limits.lost_after:
            self.filter.reset()
        self.last_ts = ts
        T_out = self.filter.update(T, ts) if self.use_filter else T
        conf = float(np.clip(np.exp(-reproj / 2.0) * min(1.0, 0.5 + 0.25 * len(obj)), 0.0, 1.0))
        timings["total"] = (time.perf_counter() - t0) * 1e3
        return TrackResult(
            pose=HeadPose(T_camera_head=T_out, confidence=conf, support=len(obj), timestamp=ts),
            detail=ArucoDetail(np.array(img, dtype=np.float64), ids_used, reproj), timings_ms=timings,
        )


def _plane_normal(frame: Frame, quad: NDArray) -> Optional[NDArray[np.float64]]:
    """Unit normal of the depth points inside the inner 70% of an image quadrilateral (None if too few)."""
    c = quad.mean(0)
    inner = (c + 0.7 * (quad - c)).astype(np.int32)
    poly = np.zeros(frame.shape, dtype=np.uint8)
    cv2.fillConvexPoly(poly, inner, 1)
    vi, ui = np.nonzero((poly > 0) & (frame.depth > 0))
    if len(vi) < 30:
        return None
    intr = frame.intrinsics
    z = frame.depth[vi, ui].astype(np.float64)
    P = unproject_pixels(np.stack([ui, vi], 1), z, intr)
    P -= P.mean(0)
    _, sv, Vt = np.linalg.svd(P, full_matrices=False)
    if sv[1] < 1e-6:
        return None
    return Vt[2]
