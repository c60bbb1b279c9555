"""The temporal thermal map: heat induced by the gaze envelope on a world-frame voxel map."""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from typing import Optional, Sequence

import cv2
import numpy as np
from numpy.typing import NDArray

from ..config import CameraConfig, ThermalConfig
from ..geometry import invert_T, project, project_points, transform_points, world_camera_pose
from ..types import Frame, Intrinsics
from .confidence import confidence_weight
from .envelope import envelope_weights
from .occlusion import EnvelopeHits, OcclusionStrategy, Sight, make_occlusion
from .palette import colorize
from .rows import take_rows
from .sampling import DepthSample, SampleGrid, body_mask, effective_stride, head_in_camera, sample_grid, to_world
from .silhouette import subject_silhouette
from .slicing import ROI, SliceView
from .voxels import VoxelStore, column_keys

_NO_SLOTS = np.zeros(0, dtype=np.intp)  # nothing heated or held this frame (read-only)
_NO_SLOTS.setflags(write=False)
_NO_WEIGHTS = np.zeros(0, dtype=np.float32)
_NO_WEIGHTS.setflags(write=False)


@dataclass
class PersonHead:
    """One of several people heating the map (issue 24): their id (their layer's key), head pose or None (not seen
    now: their layer only cools) and the pose's confidence."""

    id: int
    T_camera_head: Optional[NDArray]
    confidence: float = 1.0


@dataclass
class _Motion:
    """A head's gaze direction last frame and its smoothed angular speed (the motion weighting's state)."""

    prev_gaze: Optional[NDArray] = None
    speed: float = 0.0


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
    body_uv: Optional[NDArray[np.intp]] = None  # (B, 2) full-res pixel (u, v) of each of those points
    timings_ms: dict[str, float] = field(default_factory=dict)
    # what the clock did when the source's timestamp went back or jumped past max_dt (None: an ordinary step)
    clock_note: Optional[str] = None
    confidence_factor: float = 1.0  # 0..1 heating scale from the pose's confidence (1 when confidence_weight is off)


@dataclass
class _FrameView:
    """The last update's frame as slicing needs it: its camera, its points' pixels and voxels, what it heated."""

    T_world_camera: NDArray[np.float64]  # (4, 4) the frame's camera pose
    intr: Intrinsics  # of its colour image
    uv: NDArray[np.intp]  # (M, 2) full-res pixel (u, v) of each sampled point
    point_idx: NDArray[np.intp]  # (M,) each point's voxel slot (-1: none)
    stride: int  # the sampling grid's stride, pixels
    heated_idx: NDArray[np.intp]  # (K,) voxel slots heated this frame
    heated_w: NDArray[np.float32]  # (K,) their envelope weights
    # several people: each one's (slots heated this frame, their weights), by id (their own slice view's "now")
    heated_by: dict[int, tuple[NDArray[np.intp], NDArray[np.float32]]] = field(default_factory=dict)


class ThermalMap:
    """Voxel heat map built from its config section; reads the config at every update (sliders apply live)."""

    def __init__(self, cfg: ThermalConfig, camera: Optional[CameraConfig] = None) -> None:
        self.cfg = cfg
        self.camera = camera or CameraConfig()
        self.store = VoxelStore(cfg.voxel_size)
        self._grid_cache: dict[tuple, SampleGrid] = {}
        self._strategies: dict[str, OcclusionStrategy] = {}  # occlusion strategy per option name, built on first use
        self.reset()

    # ------------------------------------------------------------ state
    def reset(self) -> None:
        """Forget all heat and geometry."""
        self.store = VoxelStore(self.cfg.voxel_size)
        self._warm = np.zeros(0, dtype=np.intp)  # sorted slots with heat > 0: cooling and slicing touch only these
        self._n_updates = 0
        self._slot_memo: dict = {}  # per sampling grid: [store epoch, (G,) key, (G,) slot] of each grid pixel's last point
        for strategy in self._strategies.values():
            strategy.reset()
        self._last_t: Optional[float] = None  # the source's previous timestamp
        self.clock = 0.0  # the map's own time (s): follows the source's, but never runs backwards
        self._motion = _Motion()  # one person's gaze state; with several, the primary's (one of _motions)
        self._layer_warm: dict[int, NDArray[np.intp]] = {}  # per person (several people): their warm slots, sorted
        self._motions: dict[int, _Motion] = {}
        self._view: Optional[_FrameView] = None
        self._slice_views: dict[Optional[int], SliceView] = {}  # the last update's, per person (None: the map's)
        self._heated_by: dict[int, tuple[NDArray[np.intp], NDArray[np.float32]]] = {}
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
        return st.points(m), st.heat[m], colorize(st.heat[m], take_rows(st.color, m), cold_threshold=self.cfg.cold_threshold)

    def camera_pose(self, frame: Frame) -> NDArray[np.float64]:
        """T_world_camera for a frame: the frame's own, else the config's, else identity (geometry.world_camera_pose)."""
        return world_camera_pose(frame, self.camera.T_world_camera)

    # ------------------------------------------------------------ update
    def update(self, frame: Frame, T_camera_head: Optional[NDArray], *, t: Optional[float] = None,
               confidence: float = 1.0, people: Optional[Sequence[PersonHead]] = None) -> ThermalUpdate:
        """Integrate one frame; heat what the head at T_camera_head (4, 4) sees (None: the map only cools).

        t: seconds (default frame.timestamp). The step is t - previous t, clamped to [0, max_dt].
        confidence: the pose's 0..1; with thermal.confidence_weight it scales the frame's heating
        (confidence_weight(): 0 up to confidence_floor, linear to 1 at confidence_full).
        people: several people (issue 24), each heating their own layer (store.layers, by id) with the same
        occlusion and masking rules, everyone's body masked out of the map; the map's heat (store.heat) is then the
        team's, the highest of the layers. T_camera_head and confidence are the primary person's (the one whose
        head the update reports). None: one person, whose heat is the map's own (no layers).
        The steps, each timed under its name in last_timings_ms: unproject (sample the depth, drop the subject's
        body, to world; the occlusion strategy observes the frame), integrate (points into voxels), envelope
        (clear transient voxels, gather the envelope's candidates, keep those the occlusion strategy finds
        visible), induce (heat and cool).
        """
        clock = time.perf_counter
        tm: dict[str, float] = {}
        t0 = clock()
        if self.cfg.voxel_size != self.store.voxel_size:  # a new voxel size means a new grid
            self.reset()
        t, dt, raw_dt, clock_note = self._advance_clock(frame, t)
        others = [] if people is None else [ph.T_camera_head for ph in people
                                            if ph.T_camera_head is not None and ph.T_camera_head is not T_camera_head]
        sample, bodies = self._sample(frame, T_camera_head, others)
        occlusion = self._occlusion()
        occlusion.observe(sample)
        col = take_rows(frame.color.reshape(-1, 3), sample.grid.flat[sample.idx])
        tm["unproject"] = (clock() - t0) * 1e3

        t1 = clock()
        slots = self._integrate(sample, col, t)
        tm["integrate"] = (clock() - t1) * 1e3

        t2 = clock()
        unseen = self._clear_transients(sample, frame, t)  # (slots, their mean points)
        conf_f = self._confidence_factor(confidence)
        if people is None:
            factor, heat_idx, heat_w, hold_idx, n_env = self._envelope(sample, occlusion, slots, unseen, t, raw_dt,
                                                                       self._motion, conf_f)
            tm["envelope"] = (clock() - t2) * 1e3
            t3 = clock()
            self._warm = self._induce(self.store.heat, self._warm, dt, factor, heat_idx, heat_w, hold_idx, level=conf_f)
        else:
            factor, heat_idx, heat_w, n_env = self._heat_people(people, T_camera_head, sample, bodies, occlusion, slots,
                                                                unseen, t, dt, raw_dt)
            tm["envelope"] = (clock() - t2) * 1e3
            t3 = clock()
            self._team_heat()
        if len(self.store) > self.cfg.max_voxels:
            self._shrink(self.cfg.max_voxels)
            slots = self.store.find(column_keys(sample.x, sample.y, sample.z, self.store.voxel_size))
        point_heat = self.store.heat[slots]
        colors = colorize(point_heat, col, cold_threshold=self.cfg.cold_threshold)
        tm["induce"] = (clock() - t3) * 1e3
        self.last_timings_ms = tm
        uv = np.stack([sample.grid.u[sample.idx], sample.grid.v[sample.idx]], axis=1)
        self._view = _FrameView(sample.T_world_camera, sample.intr, uv, slots, sample.grid.stride, heat_idx, heat_w,
                                heated_by=self._heated_by if people is not None else {})
        self._heated_by = {}
        self._slice_views = {}
        pw = np.stack([sample.x, sample.y, sample.z], axis=1).astype(np.float32, copy=False)
        tm["total"] = (clock() - t0) * 1e3
        body_uv = None
        if sample.body is not None:
            bi = sample.valid_idx[sample.body]
            body_uv = np.stack([sample.grid.u[bi], sample.grid.v[bi]], axis=1)
        return ThermalUpdate(pw, point_heat, colors, uv, dt, factor, self._motion.speed, n_env, len(heat_idx), sample.n_body,
                             body_uv, tm, clock_note, conf_f)

    def _confidence_factor(self, confidence: float) -> float:
        cfg = self.cfg
        return confidence_weight(confidence, floor=cfg.confidence_floor, full=cfg.confidence_full) \
            if cfg.confidence_weight else 1.0

    def _envelope(self, sample: DepthSample, occlusion: OcclusionStrategy, slots: NDArray, unseen: tuple, t: float,
                  raw_dt: float, motion: _Motion, conf_f: float) -> tuple[float, NDArray, NDArray, NDArray, int]:
        """One head's (sample.head_camera) heating this frame: (motion factor, slots heated, their weights, slots
        held, voxels in the envelope). Updates `motion`."""
        factor, heat_idx, heat_w, hold_idx, n_env = 1.0, _NO_SLOTS, _NO_WEIGHTS, _NO_SLOTS, 0
        if sample.head_camera is not None:
            head_w, gaze_w = self._head_in_world(sample)
            factor = self._motion_factor(gaze_w, raw_dt, motion)
            sight, w, hold_idx = self._envelope_candidates(sample, slots, unseen, head_w, gaze_w, t)
            n_env = len(sight.voxels)
            vis = occlusion.visible(sample, sight)
            if conf_f > 0:  # a pose too unsure to count heats nothing: its envelope cools like the rest
                heat_idx, heat_w = sight.voxels[vis], w[vis]
        else:
            motion.prev_gaze = None
        return factor, heat_idx, heat_w, hold_idx, n_env

    def _heat_people(self, people: Sequence[PersonHead], T_primary: Optional[NDArray], sample: DepthSample,
                     bodies: dict[int, Optional[NDArray]], occlusion: OcclusionStrategy, slots: NDArray, unseen: tuple, t: float, dt: float,
                     raw_dt: float) -> tuple[float, NDArray, NDArray, int]:
        """Each person's envelope into their own layer, seen from their own head: everyone's body is out of the map
        (sample), and each one's own body is what the occlusion test discounts (another's blocks the view). A layer
        whose person is not in `people`, or has no pose, cools. Returns the primary's (factor, heated slots, their
        weights, envelope voxels) for the update's report."""
        st = self.store
        report, primary = (1.0, _NO_SLOTS, _NO_WEIGHTS, 0), _Motion()
        seen = set()
        for ph in people:
            seen.add(ph.id)
            motion = self._motions.setdefault(ph.id, _Motion())
            head_c, gaze_c = head_in_camera(ph.T_camera_head)
            body = bodies.get(id(ph.T_camera_head)) if ph.T_camera_head is not None else None
            own = dataclasses.replace(sample, head_camera=head_c, gaze_camera=gaze_c, body=body)
            conf_f = self._confidence_factor(ph.confidence)
            factor, heat_idx, heat_w, hold_idx, n_env = self._envelope(own, occlusion, slots, unseen, t, raw_dt,
                                                                       motion, conf_f)
            self._layer_warm[ph.id] = self._induce(st.layer(ph.id), self._layer_warm.get(ph.id, _NO_SLOTS), dt, factor,
                                                   heat_idx, heat_w, hold_idx, level=conf_f)
            self._heated_by[ph.id] = (heat_idx, heat_w)
            if ph.T_camera_head is not None and ph.T_camera_head is T_primary:
                report, primary = (factor, heat_idx, heat_w, n_env), motion
        for pid in list(st.layers):
            if pid not in seen:  # not tracked now: their attention fades as anyone's does
                self._motions.pop(pid, None)
                self._layer_warm[pid] = self._induce(st.layers[pid], self._layer_warm.get(pid, _NO_SLOTS), dt, 1.0,
                                                     _NO_SLOTS, _NO_WEIGHTS, _NO_SLOTS)
        self._motion = primary
        return report

    def _team_heat(self) -> None:
        """The map's heat from the layers: each voxel the highest of anyone's (the team attended it that much)."""
        st = self.store
        old = self._warm
        act = np.unique(np.concatenate([old, *self._layer_warm.values()])) if self._layer_warm else old
        st.heat[old] = 0.0
        if len(act) and st.layers:
            st.heat[act] = np.max(np.stack([arr[act] for arr in st.layers.values()]), axis=0)
        self._warm = act[st.heat[act] > 0]

    def layer_voxels(self, person: int, min_heat: float = 0.0) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
        """Person `person`'s warm voxels ((N, 3) mean points, world; (N,) heat); empty for an unknown person (or one
        person's map, which has no layers)."""
        arr, warm = self.store.layers.get(person), self._layer_warm.get(person, _NO_SLOTS)
        if arr is None or not len(warm):
            return np.zeros((0, 3), np.float32), np.zeros(0, np.float32)
        m = warm[arr[warm] > min_heat]
        return self.store.points(m), arr[m]

    def voxel_layers(self, min_heat: float = 0.0) -> tuple[list[int], Optional[NDArray[np.float32]]]:
        """(the people's ids, (N, P) each voxel's heat in each one's layer, in that order), the rows those of
        voxels(min_heat) (min_heat >= 0); (the ids, None) for a map without layers (one person)."""
        st = self.store
        if not st.layers:
            return [], None
        m = self._warm[st.heat[self._warm] > min_heat]
        return list(st.layers), np.stack([arr[m] for arr in st.layers.values()], axis=1)

    @property
    def people(self) -> list[int]:
        """Ids of the people with a layer (several people), in the order they came."""
        return list(self.store.layers)

    def _advance_clock(self, frame: Frame, t: Optional[float]) -> tuple[float, float, float, Optional[str]]:
        """(map time, dt clamped to [0, max_dt], raw dt, note) for this frame; remembers the source's t.

        The map keeps its own clock (last_seen, live_time and the occlusion memory read it): it starts at the first
        frame's timestamp and advances as the source's does, except that a timestamp going back (a bag's clock reset,
        a loop without a reset) holds it: it never runs backwards. A jump ahead moves it as far (what was seen
        before is that old), but heats and cools by max_dt only. Either is said in the note.
        """
        t = float(frame.timestamp if t is None else t)
        note = None
        if self._last_t is None or not np.isfinite(self._last_t):
            raw_dt = 0.0
            self.clock = t if np.isfinite(t) else 0.0
        else:
            raw_dt = t - self._last_t
        dt = float(min(max(raw_dt, 0.0), self.cfg.max_dt)) if np.isfinite(raw_dt) else 0.0
        if not np.isfinite(raw_dt):
            note = f"timestamp {t!r} is not a number of seconds: the map's clock held"
        elif raw_dt < 0:
            note = f"timestamp went back {-raw_dt:.3f} s: the map's clock held (no heating or cooling this frame)"
        elif raw_dt > self.cfg.max_dt:
            note = f"timestamp jumped {raw_dt:.3f} s ahead: the map heated and cooled {dt:.3f} s only (thermal.max_dt)"
        if np.isfinite(raw_dt):
            self.clock += max(raw_dt, 0.0)
        self._last_t = t
        return self.clock, dt, raw_dt, note

    def _grid(self, intr: Intrinsics, stride: int, phase: int) -> SampleGrid:
        """The sampling grid per camera, stride and grid phase (0..stride**2-1), built once."""
        key = (intr, stride, phase)
        g = self._grid_cache.get(key)
        if g is None:
            g = self._grid_cache[key] = sample_grid(intr, stride, phase)
        return g

    def _sample(self, frame: Frame, T_camera_head: Optional[NDArray],
                others: Sequence[NDArray] = ()) -> tuple[DepthSample, dict[int, Optional[NDArray]]]:
        """Unproject the frame on this update's strided grid (shifted every frame with sample_jitter), drop the
        subject's body round the head (and the other people's, round theirs), and take the rest to the world frame.
        Returns the sample and each head's own body mask by id() of its pose (for the occlusion)."""
        cfg, cam = self.cfg, self.camera
        s = effective_stride(cfg, frame.intrinsics)
        phase = self._n_updates % (s * s) if cfg.sample_jitter else 0
        self._n_updates += 1
        grid = self._grid(frame.intrinsics, s, phase)
        d = frame.depth.ravel()[grid.flat]
        with np.errstate(invalid="ignore"):
            valid = (d > max(cam.depth_min, 1e-6)) & (d <= cam.depth_max)  # NaN compares False
        sel = np.flatnonzero(valid)
        dv = d[sel]
        measured = np.where(valid, d, np.float32(0)).astype(np.float32, copy=False)  # the silhouette's and occlusion's
        x, y, z = grid.ray_x[sel] * dv, grid.ray_y[sel] * dv, dv
        T_world_camera = self.camera_pose(frame)
        identity = bool(np.array_equal(T_world_camera, np.eye(4)))
        head_c, gaze_c = head_in_camera(T_camera_head)
        body = self._body(grid, measured, sel, (x, y, z), head_c, T_world_camera, identity)
        bodies: dict[int, Optional[NDArray]] = {id(T_camera_head): body}
        if others:
            for T in others:
                bodies[id(T)] = own = self._body(grid, measured, sel, (x, y, z), head_in_camera(T)[0], T_world_camera,
                                                 identity)
                if own is not None:
                    body = own.copy() if body is None else body | own
        idx = sel
        if body is not None and body.any():
            keep = ~body
            idx, x, y, z = sel[keep], x[keep], y[keep], z[keep]
        xw, yw, zw = (x, y, z) if identity else to_world(x, y, z, T_world_camera)
        return DepthSample(grid, frame.intrinsics, d, valid, sel, dv, body, idx, x, y, z, xw, yw, zw, T_world_camera, identity,
                           head_c, gaze_c, measured), bodies

    def _body(self, grid: SampleGrid, measured: NDArray, sel: NDArray, xyz: tuple, head_c: Optional[NDArray],
              T_world_camera: NDArray, identity: bool) -> Optional[NDArray[np.bool_]]:
        """(V,) the valid pixels sel on the subject's own head and body (cfg.subject_mask), or None (no head).
        measured: (G,) the grid's depth where valid, 0 elsewhere."""
        cfg = self.cfg
        if head_c is None or not len(sel):
            return None
        up = np.asarray(cfg.up_camera, dtype=np.float32) if identity else \
            T_world_camera[2, :3].astype(np.float32)  # world +z seen from the camera: row 2 of R_world_camera
        up = up / max(float(np.linalg.norm(up)), 1e-9)
        if cfg.subject_mask == "silhouette":
            sil = subject_silhouette(measured.reshape(grid.shape), grid.ray_x.reshape(grid.shape),
                                     grid.ray_y.reshape(grid.shape), head_c, up)
            return sil.ravel()[sel]
        if cfg.body_radius <= 0:
            return None
        return body_mask(*xyz, head_c, up, cfg.body_radius)

    def _occlusion(self) -> OcclusionStrategy:
        """The strategy named by cfg.occlusion (read at every update: it may be switched live), one per name."""
        name = self.cfg.occlusion
        strategy = self._strategies.get(name)
        if strategy is None:
            strategy = self._strategies[name] = make_occlusion(name, self.cfg, self.camera)
        return strategy

    def _integrate(self, sample: DepthSample, col: NDArray, t: float) -> NDArray[np.intp]:
        """(M,) the voxel slot of each kept point: one hash lookup per point, insertions only for new voxels."""
        st = self.store
        keys = column_keys(sample.x, sample.y, sample.z, st.voxel_size)
        # a static camera sees the same voxel at the same pixel frame after frame: reuse that pixel's slot
        gkey, n = sample.grid.key, len(sample.depth)
        memo = self._slot_memo.get(gkey)
        if memo is None or memo[0] != st.epoch or len(memo[1]) != n:
            memo = self._slot_memo[gkey] = [st.epoch, np.full(n, -1, np.int64), np.full(n, -1, np.intp)]
        sel = sample.idx
        known = np.where(memo[1][sel] == keys, memo[2][sel], -1)
        slots, rebuilt = st.integrate(keys, col, t, known, xyz=(sample.x, sample.y, sample.z))
        memo[0] = st.epoch
        memo[1][sel], memo[2][sel] = keys, slots
        if rebuilt:
            self._rewarm()
        return slots

    def _rewarm(self) -> None:
        """The warm slots again, after the store re-hashed its slots (a rebuild)."""
        st = self.store
        self._warm = np.flatnonzero(st.heat > 0)
        self._layer_warm = {pid: np.flatnonzero(arr > 0) for pid, arr in st.layers.items()}

    def _clear_transients(self, sample: DepthSample, frame: Frame, t: float) -> tuple[NDArray[np.intp], NDArray[np.float32]]:
        """(slots of the warm voxels this frame did not observe, after clearing those the camera now sees through
        (whatever was there, a person passing, has gone); their mean points (K, 3), which every head's envelope
        reads: gathered once)."""
        st, warm = self.store, self._warm
        unseen = warm[st.last_seen[warm] < t]
        points = st.points(unseen)
        if len(unseen) and self.cfg.free_margin > 0 and len(sample.valid_idx):
            gone = self._seen_through(points, sample.T_camera_world, frame.depth, sample.intr)
            if gone.any():
                gone = unseen[gone]
                st.heat[gone] = 0.0
                for arr in st.layers.values():
                    arr[gone] = 0.0
                st.last_seen[gone] = -np.inf  # known empty: it blocks no line of sight
                left = np.flatnonzero(st.heat[unseen] > 0)
                unseen, points = unseen[left], take_rows(points, left)
        return unseen, points

    @staticmethod
    def _head_in_world(sample: DepthSample) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
        T_world_camera = sample.T_world_camera
        head_w = (T_world_camera[:3, :3] @ sample.head_camera + T_world_camera[:3, 3]).astype(np.float32)
        gaze_w = (T_world_camera[:3, :3] @ sample.gaze_camera).astype(np.float32)
        return head_w, gaze_w

    def _envelope_candidates(self, sample: DepthSample, slots: NDArray, unseen: tuple, head_w: NDArray,
                             gaze_w: NDArray, t: float) -> tuple[Sight, NDArray[np.float32], NDArray[np.intp]]:
        """(the occlusion question: the envelope's candidate voxels, their envelope weights (K,), the slots to hold).
        unseen: (slots, mean points) of the warm voxels not observed this frame (_clear_transients).

        Candidates: this frame's points in the envelope grown by half a voxel diagonal (one voxel each, a measured
        point standing for it), then the voxels' mean points tested exactly; and the warm voxels not observed now
        but seen within live_time (the sampling grid moved on). Warm unseen voxels in the envelope seen longer
        ago are held -- out of the camera's view or hidden behind the subject, the camera cannot tell whether
        the subject still sees them.
        """
        cfg, st = self.cfg, self.store
        env_kw = dict(diameter=cfg.envelope_diameter, max_range=cfg.max_range, rim_weight=cfg.rim_weight,
                      falloff_power=cfg.falloff_power, falloff=cfg.falloff, falloff_width=cfg.falloff_width,
                      falloff_core=cfg.falloff_core)
        pad = 0.87 * st.voxel_size
        gn = gaze_w / max(float(np.linalg.norm(gaze_w)), 1e-9)
        rx, ry, rz = sample.x - head_w[0], sample.y - head_w[1], sample.z - head_w[2]
        ta = rx * gn[0] + ry * gn[1] + rz * gn[2]
        rr = np.float32(cfg.envelope_diameter / 2 + pad)
        perp2 = rx * rx + ry * ry + rz * rz - ta * ta  # squared distance from the gaze line
        pi = np.flatnonzero((ta > -pad) & (ta <= cfg.max_range + pad) & (perp2 <= rr * rr))
        obs, first, inv = np.unique(slots[pi], return_index=True, return_inverse=True)
        hits = EnvelopeHits(pi, obs, inv, perp2)
        rep = pi[first]
        p_obs = st.points(obs)  # mean points, gathered once and kept aligned with the candidates
        inside, w_obs = envelope_weights(p_obs, head_w, gaze_w, **env_kw)
        inside = np.flatnonzero(inside)
        obs, rep, w_obs, p_obs = obs[inside], rep[inside], w_obs[inside], take_rows(p_obs, inside)
        unseen, p_un = unseen
        inside, w_un = envelope_weights(p_un, head_w, gaze_w, **env_kw)
        inside = np.flatnonzero(inside)
        un, w_un, p_un = unseen[inside], w_un[inside], take_rows(p_un, inside)
        live = st.last_seen[un] >= t - cfg.live_time
        hold_idx = un[~live]
        live = np.flatnonzero(live)
        un, w_un, p_un = un[live], w_un[live], take_rows(p_un, live)
        sight = Sight(head_w, gaze_w, gn, np.concatenate([obs, un]), np.concatenate([p_obs, p_un]), len(obs), rep,
                      hits, unseen, t, st)
        return sight, np.concatenate([w_obs, w_un]), hold_idx

    def _induce(self, heat: NDArray[np.float32], warm: NDArray[np.intp], dt: float, factor: float, heat_idx: NDArray,
                heat_w: NDArray, hold_idx: NDArray, *, level: float = 1.0) -> NDArray[np.intp]:
        """Heat the visible envelope voxels and cool the rest, on the warm voxels and the heated ones only (every
        other voxel is cold and stays so); held voxels keep their heat. level: the pose-confidence weight 0..1; it
        scales the envelope's weights in the thermal mode (at 0 the envelope cools like the rest, at 1 it heats in
        full), or is the heat given (accumulated keeps the highest, instant sets it). heat: the (C,) array heated
        (the map's, or a person's layer), warm its sorted warm slots; returns them after this step."""
        cfg = self.cfg
        if level != 1.0:
            heat_w = heat_w * np.float32(level)
        if cfg.mode == "thermal":
            if dt > 0:
                held = heat[hold_idx]
                act = np.union1d(warm, heat_idx)
                h = heat[act] - np.float32(cfg.cool_rate * dt)
                j = np.searchsorted(act, heat_idx)
                if cfg.periphery_cooling:
                    # dh/dt = heat_rate * f * w - cool_rate * (1 - w) * h, integrated exactly over dt (the same heat
                    # at any frame rate): the rim of a long dwell settles at heat_rate * f * w / (cool_rate * (1 - w))
                    # instead of saturating beside the attended object; the centre line (w = 1) gains heat_rate * f.
                    # w is the envelope weight times level: an unsure pose both heats and holds less
                    k = np.float32(cfg.cool_rate) * (1.0 - heat_w)
                    e = np.exp(-k * np.float32(dt))
                    with np.errstate(divide="ignore", invalid="ignore"):
                        span = np.where(k > 1e-9, (1.0 - e) / k, np.float32(dt))  # integral of exp(-k s) over dt
                    h[j] = heat[heat_idx] * e + np.float32(cfg.heat_rate * factor) * heat_w * span
                else:
                    h[j] += np.float32(cfg.cool_rate * dt * level) + np.float32(cfg.heat_rate * dt * factor) * heat_w
                np.clip(h, 0.0, 1.0, out=h)
                heat[act] = h
                heat[hold_idx] = held
                warm = act[heat[act] > 0]
        elif cfg.mode == "accumulated":
            heat[heat_idx] = np.maximum(heat[heat_idx], np.float32(level))
            warm = np.union1d(warm, heat_idx)
        else:  # instant
            heat[warm] = 0.0
            heat[heat_idx] = np.float32(level)
            warm = np.unique(heat_idx)
        return warm

    def _seen_through(self, centres: NDArray, T_camera_world: NDArray, depth: NDArray, intr: Intrinsics) -> NDArray[np.bool_]:
        """(K,) True where the camera now measures a surface at least free_margin behind the voxel centre (K, 3)
        world, at every full-resolution pixel of the voxel's footprint (so a voxel at an object's edge is not
        carved by the background beside it). depth: the frame's (H, W) depth; no return never carves."""
        p = transform_points(T_camera_world, centres)
        z = p[:, 2]
        zs = np.maximum(z, 1e-3)
        uv = np.rint(project(p, intr, min_depth=1e-3)).astype(np.intp)
        u, v = uv[:, 0], uv[:, 1]
        r = int(np.clip(np.ceil(0.5 * self.cfg.voxel_size * intr.fx / max(float(np.median(zs)), 0.3)), 1, 6))
        H, W = depth.shape
        ok = (z > 1e-3) & (u >= r) & (u < W - r) & (v >= r) & (v < H - r)
        out = np.zeros(len(p), dtype=bool)
        i = np.flatnonzero(ok)
        if len(i) == 0:
            return out
        # the footprint's nearest depth: a (2r+1)^2 erosion of the part of the image the voxels fall in (every
        # footprint lies inside it, so its border never counts), with NaN and no return (0) read as 0: unknown
        # pixels never carve, as the nearest depth then is 0
        ui, vi = u[i], v[i]
        u0, v0 = int(ui.min()) - r, int(vi.min()) - r
        box = depth[v0:int(vi.max()) + r + 1, u0:int(ui.max()) + r + 1]
        with np.errstate(invalid="ignore"):
            box = np.where(box > 0, box, np.float32(0)).astype(np.float32, copy=False)
        nearest = cv2.erode(box, np.ones((2 * r + 1, 2 * r + 1), np.uint8))
        out[i] = nearest[vi - v0, ui - u0] > z[i] + self.cfg.free_margin
        return out

    def _motion_factor(self, gaze_w: NDArray, raw_dt: float, motion: _Motion) -> float:
        """Heating scale 0..1 from the smoothed angular speed of the gaze direction (motion: that head's state)."""
        g = gaze_w / max(float(np.linalg.norm(gaze_w)), 1e-9)
        if motion.prev_gaze is not None and raw_dt > 0:
            ang = float(np.degrees(np.arccos(np.clip(float(g @ motion.prev_gaze), -1.0, 1.0))))
            speed = ang / raw_dt if raw_dt <= self.cfg.max_dt else 0.0  # after a pause the turn is unknown
            a = raw_dt / (raw_dt + 0.05)  # 50 ms smoothing against tracker jitter
            motion.speed = (1 - a) * motion.speed + a * speed
        motion.prev_gaze = g
        if not self.cfg.motion_weighting:
            return 1.0
        over = motion.speed - self.cfg.motion_threshold_deg
        return float(np.clip(1.0 - over / self.cfg.motion_falloff_deg, 0.0, 1.0))

    def _shrink(self, n_max: int) -> None:
        st = self.store
        # keep every warm voxel, then the most recently seen cold ones
        occ = st.occupied()
        score = st.last_seen[occ] + np.where(st.heat[occ] > 0, 1e12, 0.0)
        keep = occ[np.argpartition(-score, n_max - 1)[:n_max]]
        st.rebuild(keep)
        self._rewarm()

    # ------------------------------------------------------------ slicing
    def slice_view(self, person: Optional[int] = None) -> Optional[SliceView]:
        """The last update's slicing data (built on first use, then cached until the next update): of the map's
        heat (the team's, with several people), or of person `person`'s layer (None when they have no layer)."""
        if self._view is None:
            return None
        sv = self._slice_views.get(person)
        if sv is None:
            v, st = self._view, self.store
            if person is None:
                warm, heat, (hi, hw) = self._warm, st.heat, (v.heated_idx, v.heated_w)
            else:
                heat = st.layers.get(person)
                if heat is None:
                    return None
                warm = self._layer_warm.get(person, _NO_SLOTS)
                hi, hw = v.heated_by.get(person, (_NO_SLOTS, _NO_WEIGHTS))
            sv = self._slice_views[person] = self._build_slice_view(v, warm, heat, hi, hw)
        return sv

    def _build_slice_view(self, v: _FrameView, warm: NDArray[np.intp], heat: NDArray[np.float32], hi: NDArray[np.intp],
                          hw: NDArray[np.float32]) -> SliceView:
        """A SliceView of the warm slots `warm` of the heat array `heat` (the map's or a layer), seen from the last
        update's camera; hi/hw: the slots heated this frame and their weights (what is attended now)."""
        st = self.store
        lut = np.full(st.capacity + 1, -1, dtype=np.intp)
        lut[warm] = np.arange(len(warm))
        pw = lut[v.point_idx]  # point_idx -1 maps to lut[-1] = -1
        has = pw >= 0
        wp = st.points(warm)
        uvp, z = project_points(transform_points(invert_T(v.T_world_camera), wp), v.intr)
        cur = np.zeros(len(warm), dtype=np.float32)  # this frame's heating weight per warm voxel
        if len(hi):
            j = lut[hi]
            cur[j[j >= 0]] = hw[j >= 0]
        return SliceView(st.keys[warm], heat[warm], wp, uvp, z, v.uv[has, 1], v.uv[has, 0], pw[has], v.stride, v.intr,
                         self.cfg.roi_padding, self.cfg.roi_min_voxels, current_weight=cur)

    def rois_at(self, slice_percent: Optional[float] = None, person: Optional[int] = None) -> list[ROI]:
        """ROIs of gradient slice s% (default cfg.slice_percent) in the last updated frame, hottest first: of the
        map's heat, or of person `person`'s layer (several people; [] for one with no layer).

        Re-cutting at another level reuses the map and that frame's projection (slice_view()).
        """
        sv = self.slice_view(person)
        if sv is None:
            return []
        return sv.cut(self.cfg.slice_percent if slice_percent is None else float(slice_percent))
