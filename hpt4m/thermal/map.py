"""The temporal thermal map: heat induced by the gaze envelope on a world-frame voxel map."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import numpy as np
from numpy.typing import NDArray

from ..config import CameraConfig, ThermalConfig
from ..errors import FrameError
from ..geometry import invert_T
from ..types import Frame, Intrinsics
from .envelope import envelope_weights
from .occlusion import nearest_blob, visible_from
from .palette import colorize
from .slicing import ROI, SliceView
from .voxels import VoxelStore, column_keys, keys_to_coords, point_keys


@dataclass
class ThermalUpdate:
    """What one update did, for display and evaluation. Arrays of the current frame's (subsampled) cloud."""

    points_world: NDArray[np.float32]  # (M, 3) current points, world frame, metres (subject's body removed)
    point_heat: NDArray[np.float32]  # (M,) heat of each point's voxel, 0..1
    point_colors: NDArray[np.uint8]  # (M, 3) display colours: palette where warm, camera colour where cold
    point_uv: NDArray[np.intp]  # (M, 2) full-res pixel (u, v) of each point
    dt: float  # seconds applied (clamped to max_dt)
    motion_factor: float  # 0..1 heating scale from head angular speed (1 when motion weighting is off)
    head_speed_deg: float  # smoothed head angular speed, deg/s
    n_envelope: int  # current voxels inside the envelope
    n_heated: int  # of those, heated (visible from the head)
    n_body: int = 0  # points dropped as the subject's own body
    timings_ms: dict[str, float] = field(default_factory=dict)


class ThermalMap:
    """Voxel heat map built from its config section; reads the config at every update (sliders apply live)."""

    def __init__(self, cfg: ThermalConfig, camera: Optional[CameraConfig] = None) -> None:
        self.cfg = cfg
        self.camera = camera or CameraConfig()
        self.store = VoxelStore(cfg.voxel_size)
        self._grid_cache: dict = {}
        self.reset()

    # ------------------------------------------------------------ state
    def reset(self) -> None:
        """Forget all heat and geometry."""
        self.store = VoxelStore(self.cfg.voxel_size)
        self._last_t: Optional[float] = None
        self._prev_gaze: Optional[NDArray] = None
        self._speed = 0.0
        self._view: Optional[dict] = None
        self._slice_view: Optional[SliceView] = None
        self.last_timings_ms: dict[str, float] = {}

    def __len__(self) -> int:
        return len(self.store)

    def voxels(self, min_heat: float = 0.0) -> tuple[NDArray[np.float32], NDArray[np.float32], NDArray[np.uint8]]:
        """Voxels with heat > min_heat (all when min_heat < 0): ((N, 3) centres world, (N,) heat, (N, 3) display colours)."""
        st = self.store
        m = st.heat > min_heat
        return st.centres[m], st.heat[m], colorize(st.heat[m], st.color[m], cold_threshold=self.cfg.cold_threshold)

    def camera_pose(self, frame: Frame) -> NDArray[np.float64]:
        """T_world_camera for a frame: the frame's own, else the config's, else identity."""
        if frame.T_world_camera is not None:
            return np.asarray(frame.T_world_camera, dtype=np.float64)
        if self.camera.T_world_camera is not None:
            T = np.asarray(self.camera.T_world_camera, dtype=np.float64)
            if T.size != 16:
                raise FrameError(f"camera.T_world_camera must hold 16 numbers (row-major 4x4), got {T.size}")
            return T.reshape(4, 4)
        return np.eye(4)

    # ------------------------------------------------------------ update
    def _grid(self, intr: Intrinsics, stride: int) -> tuple[NDArray, NDArray, NDArray, NDArray, NDArray]:
        """Per camera and stride: flat full-res pixel index, ray x/z, ray y/z, u, v of the strided grid (all flat)."""
        key = (intr, stride)
        g = self._grid_cache.get(key)
        if g is None:
            v, u = np.mgrid[0 : intr.height : stride, 0 : intr.width : stride]
            u, v = u.ravel().astype(np.intp), v.ravel().astype(np.intp)
            gx = ((u - intr.cx) / intr.fx).astype(np.float32)
            gy = ((v - intr.cy) / intr.fy).astype(np.float32)
            g = self._grid_cache[key] = (v * intr.width + u, gx, gy, u, v)
        return g

    def update(self, frame: Frame, T_camera_head: Optional[NDArray], *, t: Optional[float] = None) -> ThermalUpdate:
        """Integrate one frame; heat what the head at T_camera_head (4, 4) sees (None: the map only cools).

        t: seconds (default frame.timestamp). The step is t - previous t, clamped to [0, max_dt].
        """
        import time

        cfg, st = self.cfg, self.store
        tm: dict[str, float] = {}
        t0 = time.perf_counter()
        if cfg.voxel_size != st.voxel_size:  # a new voxel size means a new grid
            self.reset()
            st = self.store
        t = float(frame.timestamp if t is None else t)
        raw_dt = 0.0 if self._last_t is None else t - self._last_t
        dt = float(min(max(raw_dt, 0.0), cfg.max_dt)) if np.isfinite(raw_dt) else 0.0
        self._last_t = t

        # --- unproject on a strided grid, world frame, subject removed (columns kept apart: faster than (N, 3))
        s = cfg.stride
        intr = frame.intrinsics
        flat, gx, gy, gu, gv = self._grid(intr, s)
        d = frame.depth.ravel()[flat]
        with np.errstate(invalid="ignore"):
            valid = (d > max(self.camera.depth_min, 1e-6)) & (d <= self.camera.depth_max)  # NaN compares False
        sel = np.flatnonzero(valid)
        dv = d[sel]
        x, y, z = gx[sel] * dv, gy[sel] * dv, dv
        T_wc = self.camera_pose(frame)
        head_c = gaze_c = None
        body = None
        if T_camera_head is not None:
            T_ch = np.asarray(T_camera_head, dtype=np.float64)
            if T_ch.shape == (4, 4) and np.all(np.isfinite(T_ch)):
                head_c, gaze_c = T_ch[:3, 3].astype(np.float32), T_ch[:3, 0].astype(np.float32)
                if cfg.body_radius > 0 and len(sel):
                    up = np.asarray(cfg.up_camera, dtype=np.float32) if np.array_equal(T_wc, np.eye(4)) else \
                        T_wc[2, :3].astype(np.float32)  # world +z seen from the camera: row 2 of R_wc
                    up = up / max(float(np.linalg.norm(up)), 1e-9)
                    rx, ry, rz = x - head_c[0], y - head_c[1], z - head_c[2]
                    h = rx * up[0] + ry * up[1] + rz * up[2]
                    r2 = rx * rx + ry * ry + rz * rz
                    rb2 = np.float32(cfg.body_radius**2)
                    body = (r2 <= rb2) | ((h < 0) & (r2 - h * h <= rb2))
        n_body = 0
        occ_depth = None
        if head_c is not None and cfg.occlusion == "visibility":
            occ_depth = self._occlusion_depth(d, sel, dv, body, (-(-intr.height // s), -(-intr.width // s)),
                                              self.camera.depth_max if cfg.occlusion_no_return == "free" else 0.0)
        if body is not None:
            n_body = int(np.count_nonzero(body))
            if n_body:
                keep = ~body
                sel, x, y, z = sel[keep], x[keep], y[keep], z[keep]
        col = frame.color.reshape(-1, 3)[flat[sel]]
        uv = np.stack([gu[sel], gv[sel]], axis=1)
        xc, yc, zc = x, y, z
        if not np.array_equal(T_wc, np.eye(4)):
            R, tt = T_wc[:3, :3].astype(np.float32), T_wc[:3, 3].astype(np.float32)
            x, y, z = (R[0, 0] * x + R[0, 1] * y + R[0, 2] * z + tt[0], R[1, 0] * x + R[1, 1] * y + R[1, 2] * z + tt[1],
                       R[2, 0] * x + R[2, 1] * y + R[2, 2] * z + tt[2])
        tm["unproject"] = (time.perf_counter() - t0) * 1e3

        # --- voxel-reduce and integrate
        t1 = time.perf_counter()
        keys = column_keys(x, y, z, st.voxel_size)
        order = np.argsort(keys, kind="stable")
        sk = keys[order]
        start = np.empty(len(sk), dtype=bool)
        start[:1] = True
        np.not_equal(sk[1:], sk[:-1], out=start[1:])
        ku = sk[start]
        inv = np.empty(len(sk), dtype=np.intp)
        inv[order] = np.cumsum(start) - 1
        cnt = np.diff(np.append(np.flatnonzero(start), len(sk)))
        rep = order[start]  # one measured point per voxel: the occlusion test's target (not the voxel centre)
        idx = st.integrate(ku, col[rep], cnt, t)
        tm["integrate"] = (time.perf_counter() - t1) * 1e3

        # --- envelope, occlusion, motion weighting
        t2 = time.perf_counter()
        heat_idx = np.zeros(0, dtype=np.intp)
        heat_w = np.zeros(0, dtype=np.float32)
        hold_idx = np.zeros(0, dtype=np.intp)
        n_env = 0
        factor = 1.0
        if head_c is not None:
            head_w = (T_wc[:3, :3] @ head_c + T_wc[:3, 3]).astype(np.float32)
            gaze_w = (T_wc[:3, :3] @ gaze_c).astype(np.float32)
            factor = self._motion_factor(gaze_w, raw_dt)
            env_kw = dict(diameter=cfg.envelope_diameter, max_range=cfg.max_range, rim_weight=cfg.rim_weight,
                          falloff_power=cfg.falloff_power)
            inside, w = envelope_weights(st.centres[idx], head_w, gaze_w, **env_kw)
            cand = np.flatnonzero(inside)
            n_env = len(cand)
            if len(cand):
                if cfg.occlusion == "visibility":
                    r = rep[cand]
                    tc = np.stack([xc[r], yc[r], zc[r]], axis=1)
                    vis = visible_from(head_c, tc, occ_depth, intr, stride=s, step=cfg.occlusion_step,
                                       margin=cfg.occlusion_margin, head_margin=cfg.occlusion_head_margin,
                                       tolerance=cfg.occlusion_tolerance, occupied=self._occupied_test(T_wc, t))
                    cand = cand[vis]
                elif cfg.occlusion == "nearest-blob":
                    dist = np.linalg.norm(st.centres[idx[cand]] - head_w, axis=1)
                    cand = cand[nearest_blob(keys_to_coords(ku[cand]), dist)]
            heat_idx, heat_w = idx[cand], w[cand]
            # warm voxels in the envelope but not observed now (out of the camera's view, hidden behind
            # the subject) hold their heat: the camera cannot tell whether the subject still sees them
            warm = np.flatnonzero((st.heat > 0) & (st.last_seen < t))
            if len(warm):
                win, _ = envelope_weights(st.centres[warm], head_w, gaze_w, **env_kw)
                hold_idx = warm[win]
        else:
            self._prev_gaze = None
        tm["envelope"] = (time.perf_counter() - t2) * 1e3

        # --- induction
        t3 = time.perf_counter()
        if cfg.mode == "thermal":
            held = st.heat[hold_idx]
            if dt > 0:
                st.heat -= np.float32(cfg.cool_rate * dt)
                st.heat[heat_idx] += np.float32(cfg.cool_rate * dt) + np.float32(cfg.heat_rate * dt * factor) * heat_w
                np.clip(st.heat, 0.0, 1.0, out=st.heat)
            st.heat[hold_idx] = held
        elif cfg.mode == "accumulated":
            st.heat[heat_idx] = 1.0
        else:  # instant
            st.heat[:] = 0.0
            st.heat[heat_idx] = 1.0
        if len(st) > cfg.max_voxels:
            self._shrink(cfg.max_voxels)
            idx = st.find(ku)
        point_idx = idx[inv]
        point_heat = np.where(point_idx >= 0, st.heat[np.maximum(point_idx, 0)], np.float32(0)).astype(np.float32)
        colors = colorize(point_heat, col, cold_threshold=cfg.cold_threshold)
        tm["induce"] = (time.perf_counter() - t3) * 1e3
        self.last_timings_ms = tm
        self._view = {"T_wc": T_wc, "intr": intr, "uv": uv, "point_idx": point_idx, "stride": s}
        self._slice_view = None
        tm["total"] = (time.perf_counter() - t0) * 1e3
        pw = np.stack([x, y, z], axis=1).astype(np.float32, copy=False)
        return ThermalUpdate(pw, point_heat, colors, uv, dt, factor, self._speed, n_env, len(heat_idx), n_body, tm)

    @staticmethod
    def _occlusion_depth(d: NDArray, sel: NDArray, dv: NDArray, body: Optional[NDArray], shape: tuple[int, int],
                         no_return: float) -> NDArray:
        """The strided depth image the visibility test reads: measured depth; 0 = never observed; +inf = free.

        Small no-return gaps (the IR shadow beside a foreground edge) take the farther neighbour's depth;
        other no-return pixels read `no_return` (depth_max: nothing within range; 0: unknown). The
        subject's own body, dilated over its edge pixels, counts as free: he does not block his own view.
        """
        import cv2

        occ = np.zeros(len(d), dtype=np.float32)
        occ[sel] = dv
        occ = occ.reshape(shape)
        kernel = np.ones((5, 5), np.uint8)
        holes = occ == 0
        if holes.any():
            occ = np.where(holes, cv2.dilate(occ, kernel), occ)
            occ[occ == 0] = no_return
        if body is not None and body.any():
            bm = np.zeros(len(d), dtype=np.uint8)
            bm[sel[body]] = 1
            bm = cv2.dilate(bm.reshape(shape), kernel).astype(bool)
            occ[bm] = np.inf
        return occ

    def _occupied_test(self, T_wc: NDArray, t: float):
        """(K, 3) camera-frame points -> (K,) True inside a voxel observed within occlusion_memory seconds."""
        st, since = self.store, t - self.cfg.occlusion_memory
        R, tt = T_wc[:3, :3].astype(np.float32), T_wc[:3, 3].astype(np.float32)

        def occupied(P: NDArray) -> NDArray:
            idx = st.find(point_keys(P @ R.T + tt, st.voxel_size))
            return (idx >= 0) & (st.last_seen[np.maximum(idx, 0)] >= since)

        return occupied

    def _motion_factor(self, gaze_w: NDArray, raw_dt: float) -> float:
        """Heating scale 0..1 from the smoothed angular speed of the gaze direction."""
        g = gaze_w / max(float(np.linalg.norm(gaze_w)), 1e-9)
        if self._prev_gaze is not None and raw_dt > 0:
            ang = float(np.degrees(np.arccos(np.clip(float(g @ self._prev_gaze), -1.0, 1.0))))
            speed = ang / raw_dt if raw_dt <= self.cfg.max_dt else 0.0  # after a pause the turn is unknown
            a = raw_dt / (raw_dt + 0.05)  # 50 ms smoothing against tracker jitter
            self._speed = (1 - a) * self._speed + a * speed
        self._prev_gaze = g
        if not self.cfg.motion_weighting:
            return 1.0
        over = self._speed - self.cfg.motion_threshold_deg
        return float(np.clip(1.0 - over / self.cfg.motion_falloff_deg, 0.0, 1.0))

    def _shrink(self, n_max: int) -> None:
        st = self.store
        # keep every warm voxel, then the most recently seen cold ones
        score = st.last_seen + np.where(st.heat > 0, 1e12, 0.0)
        keep = np.zeros(len(st), dtype=bool)
        keep[np.argpartition(-score, n_max - 1)[:n_max]] = True
        st.keep(keep)

    # ------------------------------------------------------------ slicing
    def slice_view(self) -> Optional[SliceView]:
        """The last update's slicing data (built on first use, then cached until the next update)."""
        if self._slice_view is None and self._view is not None:
            v, st = self._view, self.store
            warm = np.flatnonzero(st.heat > 0)
            lut = np.full(len(st) + 1, -1, dtype=np.intp)
            lut[warm] = np.arange(len(warm))
            pw = lut[v["point_idx"]]  # point_idx -1 maps to lut[-1] = -1
            has = pw >= 0
            T_cw = invert_T(v["T_wc"])
            pcam = st.centres[warm].astype(np.float64) @ T_cw[:3, :3].T + T_cw[:3, 3]
            intr: Intrinsics = v["intr"]
            z = pcam[:, 2]
            with np.errstate(divide="ignore", invalid="ignore"):
                uvp = np.stack([np.where(z > 0, pcam[:, 0] / z * intr.fx + intr.cx, np.nan),
                                np.where(z > 0, pcam[:, 1] / z * intr.fy + intr.cy, np.nan)], axis=1)
            self._slice_view = SliceView(st.keys[warm], st.heat[warm], st.centres[warm], uvp, z,
                                         v["uv"][has, 1], v["uv"][has, 0], pw[has], v["stride"], intr,
                                         self.cfg.roi_padding, self.cfg.roi_min_voxels)
        return self._slice_view

    def rois_at(self, slice_percent: Optional[float] = None, frame: Optional[Frame] = None) -> list[ROI]:
        """ROIs of gradient slice s% (default cfg.slice_percent) in the last updated frame, hottest first.

        Re-cutting at another level reuses the map and the frame's projection; `frame` is accepted for
        symmetry with the OOI stage and must be the frame last given to update() (it is not re-projected).
        """
        sv = self.slice_view()
        if sv is None:
            return []
        return sv.cut(self.cfg.slice_percent if slice_percent is None else float(slice_percent))
