"""The visibility option (the default): back faces, the map's first surface from the head, then each line of sight
checked against the depth image.

Of the envelope's candidate voxels the head sees those that
1. face it (their mean surface normal, averaged over frames, turns towards the head), except within
   occlusion_backface_core of the gaze line, where a back face is the far side of the fixated object itself;
2. lie on the first surface of the map the head sees along their direction (`first_surface`);
3. have a head-to-voxel segment that crosses only space the camera saw free (`visible_from`). The subject's own
   body counts as free; behind it, the camera's remembered background decides (occlusion_background). A moving
   camera carries that background along: each grid's remembered depth is re-projected into the new view.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Optional

import numpy as np
from numpy.typing import NDArray

from ...geometry import invert_T, project, rotation_T, transform_points
from ..envelope import gaze_offsets
from ..normals import facing, grid_normals
from ..rows import take_rows
from ..sampling import DepthSample
from .base import OcclusionStrategy, Sight
from .sightlines import first_surface, visible_from

if TYPE_CHECKING:
    from ...config import CameraConfig, ThermalConfig
    from ...types import Intrinsics
    from ..sampling import SampleGrid


class VisibilityOcclusion(OcclusionStrategy):
    """Keeps, per sampling grid, the background the camera measured behind the subject (re-projected as it moves)."""

    def __init__(self, cfg: "ThermalConfig", camera: "CameraConfig") -> None:
        self.cfg, self.camera = cfg, camera
        self.reset()

    def reset(self) -> None:
        self._background: dict = {}  # per sampling grid: ((G,) depth last measured off the subject (0: not yet),
        #                              the T_world_camera (4, 4) it was measured from)
        self._measured: Optional[NDArray] = None  # this frame's (G,) strided depth, 0 = no return
        self._frame_background: Optional[NDArray] = None  # this frame's background (None: occlusion_background off)

    def observe(self, sample: DepthSample) -> None:
        measured = sample.measured
        self._measured = measured
        self._frame_background = self._update_background(sample, measured) if self.cfg.occlusion_background else None

    def _update_background(self, sample: DepthSample, measured: NDArray) -> NDArray:
        """What the camera has seen off the subject: body pixels keep the depth measured there before he stepped in
        front; every other pixel takes this frame's depth (0 where no return). When the camera has moved since, the
        remembered depth is first re-projected into this view (`reproject_depth`)."""
        T_world_camera = sample.T_world_camera
        prev, T_prev = self._background.get(sample.grid.key, (None, None))
        if prev is None or len(prev) != len(measured):
            prev = np.zeros(len(measured), dtype=np.float32)
        elif not np.array_equal(T_prev, T_world_camera):
            prev = reproject_depth(prev, sample.grid, sample.intr, invert_T(T_world_camera) @ T_prev)
        new = measured.copy()
        if sample.body is not None and sample.body.any():
            bi = sample.valid_idx[sample.body]
            new[bi] = prev[bi]
        self._background[sample.grid.key] = (new, T_world_camera.copy())
        return new

    def visible(self, sample: DepthSample, sight: Sight) -> NDArray[np.bool_]:
        keep = np.ones(len(sight.voxels), dtype=bool)
        if self.cfg.occlusion_backface > -1:
            self._add_normals(sample, sight)
            if len(keep):
                keep = self._facing_head(sight)
        idx = np.flatnonzero(keep)
        if len(idx):
            keep[idx] = self._line_of_sight(sample, sight, idx)
        return keep

    def _add_normals(self, sample: DepthSample, sight: Sight) -> None:
        """Surface normals of the envelope's points outside the gaze core (where the back-face test applies),
        summed into their voxels."""
        hits, cfg = sight.hits, self.cfg
        if not len(hits.points):
            return
        out = np.flatnonzero(hits.perp2[hits.points] > np.float32(cfg.occlusion_backface_core**2))
        if not len(out):
            return
        g = sample.grid
        dgrid = sample.measured.reshape(g.shape)
        n_c = grid_normals(dgrid, g.ray_x.reshape(g.shape), g.ray_y.reshape(g.shape), sample.idx[hits.points[out]],
                           spacing=g.stride / sample.intr.fx)
        n_w = n_c if sample.identity else n_c @ rotation_T(sample.T_world_camera).astype(np.float32)
        sight.store.add_normals(hits.voxels, n_w, inverse=hits.inverse[out])

    def _facing_head(self, sight: Sight) -> NDArray[np.bool_]:
        """(K,) a surface facing away from the head is hidden from it (the far face of a box the camera sees) --
        except in the gaze's core, where it is the far side of the fixated object itself: attention takes in the
        object as a whole, and its far side is all the camera may have of it (subject facing the camera)."""
        cfg = self.cfg
        front = facing(sight.store.normals(sight.voxels), sight.points, sight.head) >= np.float32(cfg.occlusion_backface)
        if cfg.occlusion_backface_core > 0 and not front.all():
            front |= gaze_offsets(sight.points, sight.head, sight.gaze_unit)[1] <= np.float32(cfg.occlusion_backface_core**2)
        return front

    def _line_of_sight(self, sample: DepthSample, sight: Sight, idx: NDArray[np.intp]) -> NDArray[np.bool_]:
        """(len(idx),) of candidates idx (sorted): first the map's own surfaces from the head (cheap, on the
        envelope's voxels), then the survivors' lines of sight against the depth image (space the camera never
        saw blocks)."""
        cfg, st = self.cfg, sight.store
        every = len(idx) == len(sight.voxels)  # no copies when the back-face test kept every candidate
        pc = sight.points if every else take_rows(sight.points, idx)
        n_obs = sight.n_observed if every else int(np.searchsorted(idx, sight.n_observed))
        rep = sight.rep if every else sight.rep[idx[:n_obs]]
        T_camera_world = sample.T_camera_world
        c_un = transform_points(T_camera_world, pc[n_obs:])
        tc = np.concatenate([np.stack([sample.xc[rep], sample.yc[rep], sample.zc[rep]], axis=1), c_un.astype(np.float32)])
        occ_depth, behind = occlusion_depth(self._measured, sample.valid_idx, sample.body, sample.grid.shape,
                                            self.camera.depth_max if cfg.occlusion_no_return == "free" else 0.0,
                                            background=self._frame_background, tolerance=cfg.occlusion_tolerance)
        recent = sight.unseen[st.last_seen[sight.unseen] >= sight.t - cfg.occlusion_memory]
        vis = first_surface(sight.head, sight.gaze, pc, voxel_size=st.voxel_size,
                            thickness=cfg.occlusion_surface_gap, occluders=st.points(recent))
        vi = np.flatnonzero(vis)
        vis[vi] = visible_from(sample.head_camera, tc[vi], occ_depth, sample.intr, stride=sample.grid.stride,
                               offset=sample.grid.offset, step=cfg.occlusion_step, margin=cfg.occlusion_margin,
                               head_margin=cfg.occlusion_head_margin, tolerance=cfg.occlusion_tolerance, behind=behind,
                               reach=cfg.occlusion_body_reach, shadow_near=cfg.occlusion_shadow_near,
                               shadow_band=cfg.occlusion_shadow_band)
        return vis


def reproject_depth(depth: NDArray, grid: "SampleGrid", intr: "Intrinsics", T_new_old: NDArray) -> NDArray[np.float32]:
    """(G,) a strided depth image (0 = none) seen from a camera moved by T_new_old (4, 4: old camera frame -> new):
    each pixel's point re-projected onto the same grid of the new view, the nearest point winning a pixel; pixels
    no point lands on read 0 (not seen)."""
    on = np.flatnonzero(depth > 0)
    out = np.zeros(len(depth), dtype=np.float32)
    if not len(on):
        return out
    z = depth[on].astype(np.float64)
    p = transform_points(T_new_old, np.stack([grid.ray_x[on] * z, grid.ray_y[on] * z, z], axis=1))
    zn = p[:, 2]
    front = zn > 1e-3
    p, zn = p[front], zn[front]
    uv = project(p, intr)
    col = np.rint((uv[:, 0] - grid.offset[0]) / grid.stride).astype(np.intp)
    row = np.rint((uv[:, 1] - grid.offset[1]) / grid.stride).astype(np.intp)
    rows, cols = grid.shape
    ok = (col >= 0) & (col < cols) & (row >= 0) & (row < rows)
    cell, zn = row[ok] * cols + col[ok], zn[ok].astype(np.float32)
    order = np.lexsort((zn, cell))  # by cell, nearest first: the first of each cell is its surface
    cell, zn = cell[order], zn[order]
    first = np.ones(len(cell), dtype=bool)
    first[1:] = cell[1:] != cell[:-1]
    out[cell[first]] = zn[first]
    # a moved view samples the surfaces at other spacings: close the one-cell cracks the forward splat leaves
    # with the nearest of their 3 x 3 neighbours (nothing is invented beyond a cell of what was seen)
    import cv2

    img = out.reshape(rows, cols)
    holes = img == 0
    if holes.any():
        far = np.float32(1e9)  # not inf: OpenCV's erode border turns inf into FLT_MAX
        near = cv2.erode(np.where(holes, far, img), np.ones((3, 3), np.uint8))
        fill = holes & (near < far)
        img[fill] = near[fill]
    return out


def occlusion_depth(measured: NDArray, sel: NDArray, body: Optional[NDArray], shape: tuple[int, int],
                    no_return: float, *, background: Optional[NDArray] = None,
                    tolerance: float = 0.03) -> tuple[NDArray, Optional[NDArray]]:
    """The strided depth image the visibility test reads: measured depth; 0 = never observed; +inf = free.

    measured: (rows * cols,) strided depth, 0 = no return. Small no-return gaps (the IR shadow beside a
    foreground edge) take the farther neighbour's depth; other no-return pixels read `no_return`
    (depth_max: nothing within range; 0: unknown). The subject's own body (`body` over the valid pixels
    `sel`), dilated over its edge pixels, counts as free: he does not block his own view. Returns (depth image,
    the body's depth on those pixels (+inf elsewhere; None without a body): behind it the camera has not looked).
    background: (rows * cols,) depth the camera measured earlier at each pixel, before the subject covered
    it (0: never seen). On body pixels whose background lies behind the body, the image reads that background
    instead of free, and `behind` is +inf there: the camera has looked behind him after all.
    """
    import cv2

    occ = measured.reshape(shape).copy()
    kernel = np.ones((5, 5), np.uint8)
    holes = occ == 0
    if holes.any():
        occ = np.where(holes, cv2.dilate(occ, kernel), occ)
        occ[occ == 0] = no_return
    behind = None
    if body is not None and body.any():
        bm = np.zeros(len(measured), dtype=np.float32)
        bm[sel[body]] = measured[sel[body]]
        bm = cv2.dilate(bm.reshape(shape), kernel)  # the body's (farthest) depth, over its edge pixels too
        on = bm > 0
        occ[on] = np.inf
        behind = np.where(on, bm, np.float32(np.inf))
        if background is not None:
            bg = background.reshape(shape)
            seen = on & (bg > bm + np.float32(tolerance))  # a surface measured there beyond the body's depth
            if seen.any():
                occ[seen] = bg[seen]
                behind[seen] = np.inf
    return occ, behind
