"""Depth-only continuation: a point model of the head, built in the head frame while the face is tracked, and ICP
of the head's depth points against it from the previous pose.

The camera sees the front and sides while the face is tracked; the back of the head joins the model through the
depth-only fits themselves (icp_grow), so a full turn is covered as it happens.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np
import open3d as o3d
from numpy.typing import NDArray

from ...geometry import invert_T, project_points, transform_points, unproject_pixels
from ...types import Frame


def head_points(frame: Frame, T_camera_head: NDArray, radius: float, body: Optional[tuple[float, float]] = None,
                max_points: int = 1500) -> NDArray[np.float64]:
    """(N, 3) camera-frame depth points of the head at T_camera_head: within `radius` of its centre, and with
    `body` = (reach, drop) also the shoulders below it (head-frame z from -drop to -0.1 m, within `reach` of the
    head's vertical axis). Strided to at most max_points."""
    intr = frame.intrinsics
    c = T_camera_head[:3, 3]
    reach, drop = body if body is not None else (radius, radius)
    extent = max(radius, float(np.hypot(reach, drop)))
    if c[2] <= extent:
        return np.zeros((0, 3))
    uv, _ = project_points(c[None], intr)
    r_px = extent * intr.fx / (c[2] - extent)
    h, w = frame.depth.shape
    u0, u1 = int(max(0, uv[0, 0] - r_px)), int(min(w, uv[0, 0] + r_px + 1))
    v0, v1 = int(max(0, uv[0, 1] - r_px)), int(min(h, uv[0, 1] + r_px + 1))
    if u1 <= u0 or v1 <= v0:
        return np.zeros((0, 3))
    stride = max(1, int(np.ceil(np.sqrt((u1 - u0) * (v1 - v0) / (8 * max_points)))))  # ~8 pixels for each point kept
    vv, uu = np.mgrid[v0:v1:stride, u0:u1:stride]
    z = frame.depth[v0:v1:stride, u0:u1:stride].astype(np.float64).ravel()
    ok = (z > 0) & np.isfinite(z)
    z, uu, vv = z[ok], uu.ravel()[ok], vv.ravel()[ok]
    p = unproject_pixels(np.stack([uu, vv], axis=1), z, intr)
    q = (p - c) @ T_camera_head[:3, :3]  # head frame
    keep = (q**2).sum(1) <= radius**2
    if body is not None:
        keep |= (q[:, 2] <= -0.1) & (q[:, 2] >= -drop) & (q[:, 0] ** 2 + q[:, 1] ** 2 <= reach**2)
    p = p[keep]
    if len(p) > max_points:
        p = p[np.linspace(0, len(p) - 1, max_points).astype(np.int64)]
    return p


@dataclass
class IcpResult:
    T_camera_head: NDArray[np.float64]
    fitness: float  # share of the observed points with a model point within the correspondence distance
    rmse: float  # metres, over those


class HeadModel:
    """Head-frame points of the head seen so far, voxel-downsampled, with normals for point-to-plane ICP."""

    def __init__(self, voxel: float, max_points: int) -> None:
        self.voxel, self.max_points = voxel, max_points
        self.points = np.zeros((0, 3))
        self._cloud: Optional[o3d.geometry.PointCloud] = None
        self._cloud_points = 0  # model points when the cloud (and its normals) was last built
        self._joined = 0  # points that joined since then
        # the cloud ICP registers to is built again once the points that joined exceed this share of it (0: as soon
        # as any join). Several people (tracker.face.people_model_refresh) lag it a little: estimating the normals
        # is the costliest step of a frame, and a few new points at the edge of a model of thousands change little
        self.refresh_share = 0.0

    def __len__(self) -> int:
        return len(self.points)

    def add(self, points_camera: NDArray, T_camera_head: NDArray) -> None:
        """Add camera-frame points seen at pose T_camera_head; one point per voxel is kept (the older one), so the
        points already in the model stay as they are and the new ones follow them."""
        if not len(points_camera):
            return
        p = np.concatenate([self.points, transform_points(invert_T(T_camera_head), points_camera)])
        q = np.floor(p / self.voxel).astype(np.int64) + (1 << 20)  # one int64 key per voxel (faster than rows)
        _, first = np.unique((q[:, 0] << 42) | (q[:, 1] << 21) | q[:, 2], return_index=True)
        p = p[np.sort(first)]
        self._joined += len(p) - len(self.points)
        if len(p) > self.max_points:
            p = p[np.linspace(0, len(p) - 1, self.max_points).astype(np.int64)]
            if self.refresh_share <= 0:
                self._cloud = None  # thinned: the old points moved (a lagging cloud is still a model of the same head)
        self.points = p

    def cloud(self) -> o3d.geometry.PointCloud:
        """The model with normals for ICP, rebuilt only when points joined (estimating normals is the costly part;
        once the head is covered, most adds bring nothing new). Stale normals, even a few, cost accuracy on face-sweep."""
        if self._cloud is not None and self._joined > self.refresh_share * self._cloud_points:
            self._cloud = None
        if self._cloud is None:
            self._cloud_points, self._joined = len(self.points), 0
            pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(self.points))
            pc.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=3 * self.voxel, max_nn=20))
            # head-frame normals point away from the head centre
            n = np.asarray(pc.normals)
            flip = (n * self.points).sum(1) < 0
            n[flip] *= -1
            pc.normals = o3d.utility.Vector3dVector(n)
            self._cloud = pc
        return self._cloud

    def register(self, points_camera: NDArray, T_init: NDArray, max_distance: float, iterations: int) -> IcpResult:
        """ICP (point-to-plane) of the observed head points to the model, starting from T_init (T_camera_head)."""
        src = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points_camera))
        reg = o3d.pipelines.registration
        r = reg.registration_icp(
            src, self.cloud(), max_distance, invert_T(T_init), reg.TransformationEstimationPointToPlane(),
            reg.ICPConvergenceCriteria(max_iteration=iterations),
        )
        return IcpResult(T_camera_head=invert_T(np.asarray(r.transformation)), fitness=float(r.fitness), rmse=float(r.inlier_rmse))
