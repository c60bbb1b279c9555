"""Picture of the map: warm voxels projected over the colour image, ROI boxes drawn on top (debug, process)."""

from __future__ import annotations

from typing import Optional, Sequence

import numpy as np
from numpy.typing import NDArray

from ..geometry import invert_T, project, transform_points
from ..types import Intrinsics
from .palette import heat_to_rgb
from .slicing import ROI


def thermal_overlay(
    color: NDArray, intr: Intrinsics, T_world_camera: NDArray, centres: NDArray, heat: NDArray, *,
    voxel_size: float = 0.03, rois: Optional[Sequence[ROI]] = None, alpha: float = 0.65,
) -> NDArray[np.uint8]:
    """(H, W, 3) uint8 RGB: colour image with warm voxels (N, 3) world / heat (N,) splatted in palette colours,
    far voxels first so near ones win; ROI boxes in white with their rank."""
    import cv2

    out = np.array(color, dtype=np.uint8, copy=True)
    if len(centres):
        T_camera_world = invert_T(np.asarray(T_world_camera, dtype=np.float64))
        p = transform_points(T_camera_world, centres)
        front = p[:, 2] > 0.05
        p, h = p[front], np.asarray(heat)[front]
        order = np.argsort(-p[:, 2])
        p, h = p[order], h[order]
        u, v = project(p, intr).T  # all in front (z > 0.05)
        r = np.maximum(1, np.round(0.5 * voxel_size * intr.fx / p[:, 2])).astype(int)
        layer = out.copy()
        rgb = heat_to_rgb(h)
        for ui, vi, ri, c in zip(u.astype(int), v.astype(int), r, rgb):
            if -ri <= ui < intr.width + ri and -ri <= vi < intr.height + ri:
                cv2.rectangle(layer, (ui - ri, vi - ri), (ui + ri, vi + ri), tuple(int(x) for x in c), -1)
        out = cv2.addWeighted(layer, alpha, out, 1 - alpha, 0)
    for roi in rois or ():
        u0, v0, u1, v1 = roi.box
        cv2.rectangle(out, (u0, v0), (u1 - 1, v1 - 1), (255, 255, 255), 1)
        cv2.putText(out, f"#{roi.rank} {roi.total_heat:.1f}", (u0, max(v0 - 3, 10)), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (255, 255, 255), 1)
    return out
