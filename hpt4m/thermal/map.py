"""The temporal thermal map: heat induced by the gaze envelope on a world-frame voxel map."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import numpy as np
from numpy.typing import NDArray

from ..config import CameraConfig, ThermalConfig
from ..geometry import invert_T, world_camera_pose
from ..types import Frame, Intrinsics
from .envelope import envelope_weights, gaze_offsets
from .normals import facing, grid_normals
from .occlusion import first_surface, nearest_blob, visible_from
from .palette import colorize
from .slicing import ROI, SliceView
from .voxels import VoxelStore, column_keys, keys_to_coords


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
        self._warm = np.zeros(0, dtype=np.intp)  # sorted slots with heat > 0: cooling and slicing touch only these
        self._n_updates = 0
        self._slot_memo: dict = {}  # per sampling grid: [store epoch, (G,) key, (G,) slot] of each grid pixel's last point
        self._background: dict = {}  # per sampling grid: (G,) depth last measured off the subject (0: not yet), static camera
        self._bg_pose: Optional[NDArray] = None  # T_world_camera the background was measured from
        self._last_t: Optional[float] = None
        self._prev_gaze: Optional[NDArray] = None
        self._speed = 0.0
        self._view: Optional[dict] = None
        self._slice_view: Optional[SliceView] = None
        self.last_timings_ms: dict[str, float] = {}

    def __len__(self) -> int:
        return len(self.store)

    def voxels(self, min_heat: float = 0.0) -> tuple[NDArray[np.float32], NDArray[np.float32], NDArray[np.uint8]]:
        """Voxels with heat > min_heat (all when min_heat < 0): ((N, 3) mean observed points world -- each voxel's
        surface point, see VoxelStore.points --, (N,) heat, (N, 3) display colours)."""
        st = self.store
        if min_heat < 0:
            m = st.occupied()
        else:
            m = self._warm[st.heat[self._warm] > min_heat]
        return st.points(m), st.heat[m], colorize(st.heat[m], st.color[m], cold_threshold=self.cfg.cold_threshold)

    def camera_pose(self, frame: Frame) -> NDArray[np.float64]:
        """T_world_camera for a frame: the frame's own, else the config's, else identity (geometry.world_camera_pose)."""
        return world_camera_pose(frame, self.camera.T_world_camera)

    # ------------------------------------------------------------ update
    def _grid(self, intr: Intrinsics, stride: int, phase: int) -> tuple[NDArray, NDArray, NDArray, NDArray, NDArray, tuple]:
        """Per camera, stride and grid phase (0..stride**2-1): flat full-res pixel index, ray x/z, ray y/z, u, v of the
        strided grid (all flat), and the grid's ((rows, cols), (u0, v0) first pixel)."""
        key = (intr, stride, phase)
        g = self._grid_cache.get(key)
        if g is None:
            v0, u0 = divmod(phase, stride)
            v, u = np.mgrid[v0 : intr.height : stride, u0 : intr.width : stride]
            shape = v.shape
            u, v = u.ravel().astype(np.intp), v.ravel().astype(np.intp)
            gx = ((u - intr.cx) / intr.fx).astype(np.float32)
            gy = ((v - intr.cy) / intr.fy).astype(np.float32)
            g = self._grid_cache[key] = (v * intr.width + u, gx, gy, u, v, (shape, (u0, v0)))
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
        phase = self._n_updates % (s * s) if cfg.sample_jitter else 0
        self._n_updates += 1
        intr = frame.intrinsics
        flat, gx, gy, gu, gv, (gshape, goff) = self._grid(intr, s, phase)
        d = frame.depth.ravel()[flat]
        with np.errstate(invalid="ignore"):
            valid = (d > max(self.camera.depth_min, 1e-6)) & (d <= self.camera.depth_max)  # NaN compares False
        sel = np.flatnonzero(valid)
        dv = d[sel]
        x, y, z = gx[sel] * dv, gy[sel] * dv, dv
        T_wc = self.camera_pose(frame)
        identity = bool(np.array_equal(T_wc, np.eye(4)))
        head_c = gaze_c = None
        body = None
        if T_camera_head is not None:
            T_ch = np.asarray(T_camera_head, dtype=np.float64)
            if T_ch.shape == (4, 4) and np.all(np.isfinite(T_ch)):
                head_c, gaze_c = T_ch[:3, 3].astype(np.float32), T_ch[:3, 0].astype(np.float32)
                if cfg.body_radius > 0 and len(sel):
                    up = np.asarray(cfg.up_camera, dtype=np.float32) if identity else \
                        T_wc[2, :3].astype(np.float32)  # world +z seen from the camera: row 2 of R_wc
                    up = up / max(float(np.linalg.norm(up)), 1e-9)
                    rx, ry, rz = x - head_c[0], y - head_c[1], z - head_c[2]
                    h = rx * up[0] + ry * up[1] + rz * up[2]
                    r2 = rx * rx + ry * ry + rz * rz
                    rb2 = np.float32(cfg.body_radius**2)
                    body = (r2 <= rb2) | ((h < 0) & (r2 - h * h <= rb2))
        n_body = 0
        sel_all, dv_all, body_all = sel, dv, body  # the depth images below need every valid pixel
        measured = bg_prev = None
        if cfg.occlusion == "visibility":  # the strided depth the visibility test (and the background) read
            measured = np.zeros(len(d), dtype=np.float32)
            measured[sel_all] = dv_all
        if cfg.occlusion == "visibility" and cfg.occlusion_background:
            # what the static camera has seen off the subject: body pixels keep the depth measured there before he
            # stepped in front; every other pixel takes this frame's depth (0 where no return)
            if self._bg_pose is None or not np.array_equal(self._bg_pose, T_wc):
                self._background.clear()
                self._bg_pose = T_wc.copy()
            bkey = (intr, s, phase)
            bg_prev = self._background.get(bkey)
            if bg_prev is None or len(bg_prev) != len(d):
                bg_prev = np.zeros(len(d), dtype=np.float32)
            bg_new = measured.copy()
            if body is not None and body.any():
                bi = sel_all[body]
                bg_new[bi] = bg_prev[bi]
            self._background[bkey] = bg_prev = bg_new  # the occlusion test reads this frame's background
        if body is not None:
            n_body = int(np.count_nonzero(body))
            if n_body:
                keep = ~body
                sel, x, y, z = sel[keep], x[keep], y[keep], z[keep]
        col = frame.color.reshape(-1, 3)[flat[sel]]
        xc, yc, zc = x, y, z
        if not identity:
            R, tt = T_wc[:3, :3].astype(np.float32), T_wc[:3, 3].astype(np.float32)
            x, y, z = (R[0, 0] * x + R[0, 1] * y + R[0, 2] * z + tt[0], R[1, 0] * x + R[1, 1] * y + R[1, 2] * z + tt[1],
                       R[2, 0] * x + R[2, 1] * y + R[2, 2] * z + tt[2])
        tm["unproject"] = (time.perf_counter() - t0) * 1e3

        # --- integrate: one hash lookup per point, insertions only for new voxels
        t1 = time.perf_counter()
        keys = column_keys(x, y, z, st.voxel_size)
        # a static camera sees the same voxel at the same pixel frame after frame: reuse that pixel's slot
        memo = self._slot_memo.get((intr, s, phase))
        if memo is None or memo[0] != st.epoch or len(memo[1]) != len(d):
            memo = self._slot_memo[(intr, s, phase)] = [st.epoch, np.full(len(d), -1, np.int64), np.full(len(d), -1, np.intp)]
        mk, ms = memo[1][sel], memo[2][sel]
        known = np.where(mk == keys, ms, -1)
        slots, rebuilt = st.integrate(keys, col, t, known, xyz=(x, y, z))
        memo[0] = st.epoch
        memo[1][sel], memo[2][sel] = keys, slots
        if rebuilt:
            self._warm = np.flatnonzero(st.heat > 0)
        tm["integrate"] = (time.perf_counter() - t1) * 1e3

        # --- transient voxels, envelope, occlusion, motion weighting
        t2 = time.perf_counter()
        warm = self._warm
        unseen = warm[st.last_seen[warm] < t]  # warm voxels this frame did not observe
        T_cw = None
        if len(unseen) and cfg.free_margin > 0 and len(sel_all):
            # the camera sees through a warm voxel now: whatever was there (a person passing) has gone
            T_cw = invert_T(T_wc)
            gone = unseen[self._seen_through(st.points(unseen), T_cw, frame.depth, intr)]
            if len(gone):
                st.heat[gone] = 0.0
                st.last_seen[gone] = -np.inf  # known empty: it blocks no line of sight
                unseen = unseen[st.heat[unseen] > 0]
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
                          falloff_power=cfg.falloff_power, falloff=cfg.falloff, falloff_width=cfg.falloff_width,
                          falloff_core=cfg.falloff_core)
            # candidates: this frame's points in the envelope grown by half a voxel diagonal (one voxel each,
            # a measured point standing for it), then the voxels' mean points tested exactly
            pad = 0.87 * st.voxel_size
            gn = gaze_w / max(float(np.linalg.norm(gaze_w)), 1e-9)
            rx, ry, rz = x - head_w[0], y - head_w[1], z - head_w[2]
            ta = rx * gn[0] + ry * gn[1] + rz * gn[2]
            rr = np.float32(cfg.envelope_diameter / 2 + pad)
            perp2 = rx * rx + ry * ry + rz * rz - ta * ta  # squared distance from the gaze line
            pi = np.flatnonzero((ta > -pad) & (ta <= cfg.max_range + pad) & (perp2 <= rr * rr))
            obs, first, inv = np.unique(slots[pi], return_index=True, return_inverse=True)
            if cfg.occlusion == "visibility" and cfg.occlusion_backface > -1 and len(pi):
                # surface normals of the envelope's points outside the gaze core (where the back-face test below
                # applies), summed into their voxels
                out = np.flatnonzero(perp2[pi] > np.float32(cfg.occlusion_backface_core**2))
                if len(out):
                    dgrid = np.where(valid, d, np.float32(0)).astype(np.float32).reshape(gshape)
                    n_c = grid_normals(dgrid, gx.reshape(gshape), gy.reshape(gshape), sel[pi[out]], spacing=s / intr.fx)
                    st.add_normals(obs, n_c if identity else n_c @ T_wc[:3, :3].T.astype(np.float32), inverse=inv[out])
            rep = pi[first]
            p_obs = st.points(obs)  # mean points, gathered once and kept aligned with the candidates below
            inside, w_obs = envelope_weights(p_obs, head_w, gaze_w, **env_kw)
            obs, rep, w_obs, p_obs = obs[inside], rep[inside], w_obs[inside], p_obs[inside]
            # warm voxels not observed now: still present if seen within live_time (the sampling grid moved on),
            # else held -- out of the camera's view or hidden behind the subject, the camera cannot tell whether
            # the subject still sees them
            p_un = st.points(unseen)
            inside, w_un = envelope_weights(p_un, head_w, gaze_w, **env_kw)
            un, w_un, p_un = unseen[inside], w_un[inside], p_un[inside]
            live = st.last_seen[un] >= t - cfg.live_time
            hold_idx = un[~live]
            un, w_un, p_un = un[live], w_un[live], p_un[live]
            cand = np.concatenate([obs, un])
            cw = np.concatenate([w_obs, w_un])
            pc = np.concatenate([p_obs, p_un])  # (len(cand), 3) mean points of cand: obs first, then un
            n_env = len(cand)
            if len(cand) and cfg.occlusion == "visibility" and cfg.occlusion_backface > -1:
                # a surface facing away from the head is hidden from it (the far face of a box the camera sees) --
                # except in the gaze's core, where it is the far side of the fixated object itself: attention takes
                # in the object as a whole, and its far side is all the camera may have of it (subject facing camera)
                front = facing(st.normals(cand), pc, head_w) >= np.float32(cfg.occlusion_backface)
                if cfg.occlusion_backface_core > 0 and not front.all():
                    front |= gaze_offsets(pc, head_w, gn)[1] <= np.float32(cfg.occlusion_backface_core**2)
                nb = len(obs)
                obs, rep, un = obs[front[:nb]], rep[front[:nb]], un[front[nb:]]
                cand, cw, pc = cand[front], cw[front], pc[front]
            if len(cand):
                if cfg.occlusion == "visibility":
                    if T_cw is None:
                        T_cw = invert_T(T_wc)
                    c_un = pc[len(obs):].astype(np.float64) @ T_cw[:3, :3].T + T_cw[:3, 3]
                    tc = np.concatenate([np.stack([xc[rep], yc[rep], zc[rep]], axis=1), c_un.astype(np.float32)])
                    occ_depth, behind = self._occlusion_depth(measured, sel_all, body_all, gshape,
                                                              self.camera.depth_max if cfg.occlusion_no_return == "free" else 0.0,
                                                              background=bg_prev, tolerance=cfg.occlusion_tolerance)
                    # first the map's own surfaces from the head (cheap, on the envelope's voxels), then the
                    # survivors' lines of sight against the depth image (space the camera never saw blocks)
                    recent = unseen[st.last_seen[unseen] >= t - cfg.occlusion_memory]
                    vis = first_surface(head_w, gaze_w, pc, voxel_size=st.voxel_size,
                                        thickness=cfg.occlusion_surface_gap, occluders=st.points(recent))
                    vi = np.flatnonzero(vis)
                    vis[vi] = visible_from(head_c, tc[vi], occ_depth, intr, stride=s, offset=goff, step=cfg.occlusion_step,
                                           margin=cfg.occlusion_margin, head_margin=cfg.occlusion_head_margin,
                                           tolerance=cfg.occlusion_tolerance, behind=behind, reach=cfg.occlusion_body_reach,
                                           shadow_near=cfg.occlusion_shadow_near, shadow_band=cfg.occlusion_shadow_band)
                    cand, cw = cand[vis], cw[vis]
                elif cfg.occlusion == "nearest-blob":
                    dist = np.linalg.norm(pc - head_w, axis=1)
                    keep = nearest_blob(keys_to_coords(st.keys[cand]), dist)
                    cand, cw = cand[keep], cw[keep]
            heat_idx, heat_w = cand, cw
        else:
            self._prev_gaze = None
        tm["envelope"] = (time.perf_counter() - t2) * 1e3

        # --- induction, on the warm voxels and the heated ones only (every other voxel is cold and stays so)
        t3 = time.perf_counter()
        if cfg.mode == "thermal":
            if dt > 0:
                held = st.heat[hold_idx]
                act = np.union1d(warm, heat_idx)
                h = st.heat[act] - np.float32(cfg.cool_rate * dt)
                j = np.searchsorted(act, heat_idx)
                if cfg.periphery_cooling:
                    # dh/dt = heat_rate * f * w - cool_rate * (1 - w) * h, integrated exactly over dt (the same heat
                    # at any frame rate): the rim of a long dwell settles at heat_rate * f * w / (cool_rate * (1 - w))
                    # instead of saturating beside the attended object; the centre line (w = 1) gains heat_rate * f
                    k = np.float32(cfg.cool_rate) * (1.0 - heat_w)
                    e = np.exp(-k * np.float32(dt))
                    with np.errstate(divide="ignore", invalid="ignore"):
                        span = np.where(k > 1e-9, (1.0 - e) / k, np.float32(dt))  # integral of exp(-k s) over dt
                    h[j] = st.heat[heat_idx] * e + np.float32(cfg.heat_rate * factor) * heat_w * span
                else:
                    h[j] += np.float32(cfg.cool_rate * dt) + np.float32(cfg.heat_rate * dt * factor) * heat_w
                np.clip(h, 0.0, 1.0, out=h)
                st.heat[act] = h
                st.heat[hold_idx] = held
                warm = act[st.heat[act] > 0]
        elif cfg.mode == "accumulated":
            st.heat[heat_idx] = 1.0
            warm = np.union1d(warm, heat_idx)
        else:  # instant
            st.heat[warm] = 0.0
            st.heat[heat_idx] = 1.0
            warm = np.unique(heat_idx)
        self._warm = warm
        if len(st) > cfg.max_voxels:
            self._shrink(cfg.max_voxels)
            slots = st.find(column_keys(x, y, z, st.voxel_size))
        point_heat = st.heat[slots]
        colors = colorize(point_heat, col, cold_threshold=cfg.cold_threshold)
        tm["induce"] = (time.perf_counter() - t3) * 1e3
        self.last_timings_ms = tm
        uv = np.stack([gu[sel], gv[sel]], axis=1)
        self._view = {"T_wc": T_wc, "intr": intr, "uv": uv, "point_idx": slots, "stride": s, "heated": (heat_idx, heat_w)}
        self._slice_view = None
        pw = np.stack([x, y, z], axis=1).astype(np.float32, copy=False)
        tm["total"] = (time.perf_counter() - t0) * 1e3
        return ThermalUpdate(pw, point_heat, colors, uv, dt, factor, self._speed, n_env, len(heat_idx), n_body, tm)

    def _seen_through(self, centres: NDArray, T_cw: NDArray, depth: NDArray, intr: Intrinsics) -> NDArray[np.bool_]:
        """(K,) True where the camera now measures a surface at least free_margin behind the voxel centre (K, 3)
        world, at every full-resolution pixel of the voxel's footprint (so a voxel at an object's edge is not
        carved by the background beside it). depth: the frame's (H, W) depth; no return never carves."""
        p = centres.astype(np.float64) @ T_cw[:3, :3].T + T_cw[:3, 3]
        z = p[:, 2]
        zs = np.maximum(z, 1e-3)
        u = np.rint(p[:, 0] / zs * intr.fx + intr.cx).astype(np.intp)
        v = np.rint(p[:, 1] / zs * intr.fy + intr.cy).astype(np.intp)
        r = int(np.clip(np.ceil(0.5 * self.cfg.voxel_size * intr.fx / max(float(np.median(zs)), 0.3)), 1, 6))
        H, W = depth.shape
        ok = (z > 1e-3) & (u >= r) & (u < W - r) & (v >= r) & (v < H - r)
        out = np.zeros(len(p), dtype=bool)
        i = np.flatnonzero(ok)
        if len(i) == 0:
            return out
        off = np.arange(-r, r + 1)
        win = depth[v[i, None, None] + off[None, :, None], u[i, None, None] + off[None, None, :]].reshape(len(i), -1)
        with np.errstate(invalid="ignore"):
            known = np.all(win > 0, axis=1)  # NaN and 0 (no return) compare False: unknown, keep the voxel
            out[i] = known & (win.min(axis=1) > z[i] + self.cfg.free_margin)
        return out

    @staticmethod
    def _occlusion_depth(measured: NDArray, sel: NDArray, body: Optional[NDArray], shape: tuple[int, int],
                         no_return: float, *, background: Optional[NDArray] = None,
                         tolerance: float = 0.03) -> tuple[NDArray, Optional[NDArray]]:
        """The strided depth image the visibility test reads: measured depth; 0 = never observed; +inf = free.

        measured: (rows * cols,) strided depth, 0 = no return. Small no-return gaps (the IR shadow beside a
        foreground edge) take the farther neighbour's depth; other no-return pixels read `no_return`
        (depth_max: nothing within range; 0: unknown). The subject's own body (`body` over the valid pixels
        `sel`), dilated over its edge pixels, counts as free: he does not block his own view. Returns (depth image,
        the body's depth on those pixels (+inf elsewhere; None without a body): behind it the camera has not looked).
        background: (rows * cols,) depth a static camera measured earlier at each pixel, before the subject covered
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
        occ = st.occupied()
        score = st.last_seen[occ] + np.where(st.heat[occ] > 0, 1e12, 0.0)
        keep = occ[np.argpartition(-score, n_max - 1)[:n_max]]
        st.rebuild(keep)
        self._warm = np.flatnonzero(st.heat > 0)

    # ------------------------------------------------------------ slicing
    def slice_view(self) -> Optional[SliceView]:
        """The last update's slicing data (built on first use, then cached until the next update)."""
        if self._slice_view is None and self._view is not None:
            v, st = self._view, self.store
            warm = self._warm
            lut = np.full(st.capacity + 1, -1, dtype=np.intp)
            lut[warm] = np.arange(len(warm))
            pw = lut[v["point_idx"]]  # point_idx -1 maps to lut[-1] = -1
            has = pw >= 0
            T_cw = invert_T(v["T_wc"])
            wp = st.points(warm)
            pcam = wp.astype(np.float64) @ T_cw[:3, :3].T + T_cw[:3, 3]
            intr: Intrinsics = v["intr"]
            z = pcam[:, 2]
            with np.errstate(divide="ignore", invalid="ignore"):
                uvp = np.stack([np.where(z > 0, pcam[:, 0] / z * intr.fx + intr.cx, np.nan),
                                np.where(z > 0, pcam[:, 1] / z * intr.fy + intr.cy, np.nan)], axis=1)
            cur = np.zeros(len(warm), dtype=np.float32)  # this frame's heating weight per warm voxel
            hi, hw = v["heated"]
            if len(hi):
                j = lut[hi]
                cur[j[j >= 0]] = hw[j >= 0]
            self._slice_view = SliceView(st.keys[warm], st.heat[warm], wp, uvp, z,
                                         v["uv"][has, 1], v["uv"][has, 0], pw[has], v["stride"], intr,
                                         self.cfg.roi_padding, self.cfg.roi_min_voxels, current_weight=cur)
        return self._slice_view

    def rois_at(self, slice_percent: Optional[float] = None) -> list[ROI]:
        """ROIs of gradient slice s% (default cfg.slice_percent) in the last updated frame, hottest first.

        Re-cutting at another level reuses the map and that frame's projection (slice_view()).
        """
        sv = self.slice_view()
        if sv is None:
            return []
        return sv.cut(self.cfg.slice_percent if slice_percent is None else float(slice_percent))
