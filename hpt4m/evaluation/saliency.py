"""The thermal map as an attention map in the camera's view, scored against the true attention density with the
saliency benchmark's metrics (hpt4m.metrics.saliency), beside a centre prior that needs no tracking.

Every `every`th frame, each map's view: its warm voxels projected into the frame's camera, each over its footprint,
the hottest per cell of a coarse grid (`grid_width` cells across); not only what the camera sees now (the subject often stands in front of
what he looks at, and the map remembers it). The truth for that frame: the true fixations of the last `window_s` seconds (the frames of a fixation
of the true gaze, by the gaze-hit filter of hpt4m.metrics.attention; by default the map's memory, 1 / cool_rate: the
time full heat takes to cool off), each at the true fixated point (GroundTruth.gaze_point) projected into the
frame's camera; their density blurs each by the head-gaze envelope's angle: a Gaussian whose sigma is half the
envelope's angular radius seen from the head, atan(radius / distance) / 2, at the point's distance. Heat per
instance: each true object's hottest voxel (within its radius + one voxel of its centre) against the share of the
window's fixations whose true point lies on it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import numpy as np
from numpy.typing import NDArray

from ..geometry import invert_T, transform_points
from ..metrics.attention import MetricParams
from ..metrics.saliency import METRICS, centre_prior, distribution_scores, fixation_density, saliency_scores
from ..metrics.target import fixation_mask
from ..types import Frame, Intrinsics

CENTRE_PRIOR = "centre_prior"
MAX_SPLAT = 3  # cells: the largest half-width a voxel's footprint is splatted over (a voxel right at the camera)
DEFINITIONS = {
    "map": "each map's heat in the camera's view: its warm voxels projected into the frame's camera (through the "
           "subject, who often stands in front of what he looks at), the hottest per cell of the grid",
    "fixations": "the true fixated points (where the true gaze ray meets the world) of the frames of a true-gaze "
                 "fixation within the last window_s seconds, projected into the frame's camera",
    "density": "those fixations, each blurred by a Gaussian of sigma = half the envelope's angular radius seen from "
               "the head (atan(envelope radius / distance) / 2), summed and normalised",
    "centre_prior": "pysaliency's GaussianSaliencyMapModel (sigma half the image's width and height): the baseline "
                    "that needs no tracking",
    "per_instance": "each true object's hottest voxel (within its radius + one voxel), over all objects', against the share of the window's "
                    "fixations on it (CC, KL, SIM); frames whose fixations are all off the objects are left out",
    "on_object": "the same scores over the frames whose window's true fixations all lie on objects (a head ray aimed "
                 "at a thin object's centre can pass it and meet the table behind it)",
    "metrics": "AUC_Judd, AUC_Borji, NSS, CC, KL (the density's KL from the map; lower is better), SIM with the "
               "MIT/Tuebingen benchmark definitions (pysaliency); each the mean over the sampled frames",
}


@dataclass
class _Sample:
    i: int  # index of the frame in the truth trace
    T_world_camera: NDArray[np.float64]
    intr: Intrinsics
    maps: dict = field(default_factory=dict)  # (occlusion, mode) -> (grid (H, W) heat, per-object hottest heat (O,) or None)


class SaliencyRecorder:
    """Collects the truth of every frame and the maps' views of every `every`th; `summary()` scores them."""

    def __init__(self, *, every: int, envelope_radius: float, window_s: float, voxel_size: float, grid_width: int = 80,
                 params: Optional[MetricParams] = None):
        if every < 1:
            raise ValueError(f"every must be >= 1, got {every}")
        self.every, self.radius, self.window_s, self.grid_width = every, envelope_radius, window_s, grid_width
        self.params = params or MetricParams()
        self.t: list[float] = []
        self.gaze: list[NDArray] = []
        self.point: list[NDArray] = []
        self.eye: list[NDArray] = []
        self.obj: list[Optional[str]] = []
        self.samples: list[_Sample] = []
        self.object_names: list[str] = []
        self.objects: list[tuple[NDArray, float]] = []  # (centre world (3,), radius + one voxel) per true object
        self.voxel_size = voxel_size
        self._n = 0

    @property
    def sampling(self) -> bool:
        """The frame last given to frame() is one whose maps are sampled."""
        return bool(self.samples) and self.samples[-1].i == self._n - 1

    def frame(self, f: Frame, T_world_camera: NDArray) -> None:
        """Record frame f's truth (call once per frame, before sample())."""
        tr = f.truth
        T_wh = T_world_camera @ tr.T_camera_head
        self.t.append(float(f.timestamp))
        self.gaze.append(T_wh[:3, 0] / np.linalg.norm(T_wh[:3, 0]))
        self.eye.append(T_wh[:3, 3].copy())
        gp = getattr(tr, "gaze_point", None)
        self.point.append(np.full(3, np.nan) if gp is None else transform_points(T_world_camera, np.asarray(gp)[None])[0])
        self.obj.append(getattr(tr, "gaze_object", None))
        self.object_names = [o.name for o in tr.objects]
        self.objects = [(transform_points(T_world_camera, np.asarray(o.position_camera)[None])[0].astype(np.float32),
                         0.5 * float(np.max(o.size)) + self.voxel_size) for o in tr.objects]
        if self._n % self.every == 0:
            self.samples.append(_Sample(self._n, np.asarray(T_world_camera, dtype=np.float64).copy(), f.intrinsics))
        self._n += 1

    def sample(self, key: tuple[str, str], m) -> None:
        """One map's view of the sampled frame, key (occlusion option, mode), from the map `m` (ThermalMap) just
        updated with it: its warm voxels (their mean observed points) projected into the frame's camera, the
        hottest per grid cell. The projection does not stop at what the camera sees now: the subject often stands
        in front of what he looks at, and the map remembers it."""
        s = self.samples[-1]
        W, H = s.intr.width, s.intr.height
        scale = W / self.grid_width
        grid = np.zeros((int(np.ceil(H / scale)), self.grid_width), dtype=np.float64)
        pts, heat, _ = m.voxels()
        heat = np.asarray(heat, dtype=np.float64)
        if len(heat):
            pc = transform_points(invert_T(s.T_world_camera), np.asarray(pts, dtype=np.float64))
            z = pc[:, 2]
            ok = z > 0.05
            u = s.intr.fx * pc[ok, 0] / z[ok] + s.intr.cx
            v = s.intr.fy * pc[ok, 1] / z[ok] + s.intr.cy
            gx, gy = np.floor(u / scale).astype(np.int64), np.floor(v / scale).astype(np.int64)
            # each voxel covers its footprint (a voxel_size cube seen at depth z), not one cell: no gaps between voxels
            half = np.clip(np.round(0.5 * self.voxel_size * s.intr.fx / (z[ok] * scale)), 0, MAX_SPLAT).astype(np.int64)
            h_ok = heat[ok]
            for h in np.unique(half):
                sel = half == h
                for dy in range(-h, h + 1):
                    for dx in range(-h, h + 1):
                        x, y = gx[sel] + dx, gy[sel] + dy
                        inside = (x >= 0) & (y >= 0) & (x < grid.shape[1]) & (y < grid.shape[0])
                        np.maximum.at(grid, (y[inside], x[inside]), h_ok[sel][inside])
        per_obj = None
        if self.objects:
            per_obj = np.zeros(len(self.objects))
            for k, (c, r) in enumerate(self.objects):
                if len(heat):
                    near = np.einsum("ij,ij->i", pts - c, pts - c) <= r * r
                    per_obj[k] = float(heat[near].max()) if near.any() else 0.0
        s.maps[key] = (grid, per_obj)

    def summary(self) -> dict:
        """{"maps": {occlusion: {mode: {metric: mean, "n"}}}, "centre_prior": {...}, "per_instance": {occlusion:
        {mode: {CC, KL, SIM, n}}}, ...}."""
        t = np.asarray(self.t)
        fix = fixation_mask(t, np.asarray(self.gaze).reshape(-1, 3), self.params)
        pts, eyes = np.asarray(self.point).reshape(-1, 3), np.asarray(self.eye).reshape(-1, 3)
        fix &= np.isfinite(pts).all(axis=1)
        names = {n: k for k, n in enumerate(self.object_names)}
        scores: dict = {}
        scores_on: dict = {}  # the samples whose window's fixations all lie on objects
        inst: dict = {}
        on_obj = np.array([o is not None for o in self.obj], dtype=bool)
        used = used_on = 0
        for s in self.samples:
            if not s.maps:
                continue
            win = fix & (t <= t[s.i]) & (t > t[s.i] - self.window_s)
            if not win.any():
                continue
            grid0 = next(iter(s.maps.values()))[0]
            xs, ys, sig = self._project(pts[win], eyes[win], s, grid0.shape)
            if not len(xs):
                continue
            used += 1
            density = fixation_density(grid0.shape, xs, ys, sig)
            xi, yi = np.floor(xs + 0.5).astype(np.int64), np.floor(ys + 0.5).astype(np.int64)
            all_on = bool(on_obj[win].all())
            used_on += all_on
            for key, (grid, _) in [*s.maps.items(), (CENTRE_PRIOR, (centre_prior(grid0.shape), None))]:
                sc = saliency_scores(grid, xi, yi, density)
                scores.setdefault(key, []).append(sc)
                if all_on:
                    scores_on.setdefault(key, []).append(sc)
            true_obj = np.zeros(len(self.object_names))
            for o in np.asarray(self.obj, dtype=object)[win]:
                if o in names:
                    true_obj[names[o]] += 1
            if true_obj.sum() > 0 and len(true_obj) >= 2:
                for key, (_, per_obj) in s.maps.items():
                    if per_obj is not None:
                        inst.setdefault(key, []).append(distribution_scores(per_obj, true_obj))
        return {"samples": used, "sampled_frames": len(self.samples), "every": self.every, "window_s": self.window_s,
                "grid_width": self.grid_width, "envelope_radius_m": self.radius, "definitions": DEFINITIONS,
                "maps": _nest({k: _mean(v, METRICS) for k, v in scores.items() if k != CENTRE_PRIOR}),
                CENTRE_PRIOR: _mean(scores.get(CENTRE_PRIOR, []), METRICS),
                "on_object": {"samples": used_on,
                              "maps": _nest({k: _mean(v, METRICS) for k, v in scores_on.items() if k != CENTRE_PRIOR}),
                              CENTRE_PRIOR: _mean(scores_on.get(CENTRE_PRIOR, []), METRICS)},
                "per_instance": _nest({k: _mean(v, ("CC", "KL", "SIM")) for k, v in inst.items()})}

    def _project(self, pts: NDArray, eyes: NDArray, s: _Sample, shape: tuple[int, int]):
        """Grid coordinates (x, y: cell units, cell centres at integers) and sigma (cells) of the fixated points seen
        in sample s's camera."""
        pc = transform_points(invert_T(s.T_world_camera), pts)
        z = pc[:, 2]
        front = z > 0.05
        pc, z, eyes, pts = pc[front], z[front], eyes[front], pts[front]
        scale = s.intr.width / self.grid_width
        u = s.intr.fx * pc[:, 0] / z + s.intr.cx
        v = s.intr.fy * pc[:, 1] / z + s.intr.cy
        xs, ys = u / scale - 0.5, v / scale - 0.5
        inside = (xs >= -0.5) & (ys >= -0.5) & (xs < shape[1] - 0.5) & (ys < shape[0] - 0.5)
        d = np.linalg.norm(pts - eyes, axis=1)
        sigma_m = d * np.tan(0.5 * np.arctan(self.radius / np.maximum(d, 1e-6)))  # half the envelope's angle
        sig = s.intr.fx * sigma_m / z / scale
        return xs[inside], ys[inside], sig[inside]


def _nest(d: dict) -> dict:
    """{(occlusion, mode): v} -> {occlusion: {mode: v}}."""
    out: dict = {}
    for (occ, mode), v in d.items():
        out.setdefault(occ, {})[mode] = v
    return out


def _mean(rows: list[dict], keys) -> dict:
    out = {"n": len(rows)}
    for k in keys:
        v = [r[k] for r in rows if r.get(k) is not None and np.isfinite(r[k])]
        out[k] = round(float(np.mean(v)), 4) if v else None
    return out


def format_saliency(sal: dict) -> str:
    """The saliency summary as a text table: one row per occlusion option and mode, then the centre prior."""
    fmt = lambda v: "-" if v is None else f"{v:.3f}"
    lines = [f"saliency ({sal['samples']} frames scored, fixations of the last {sal['window_s']:.2f} s): "
             + "  ".join(f"{k:>9s}" for k in METRICS)]
    rows = [(f"{occ}/{mode}", v) for occ, d in sal["maps"].items() for mode, v in d.items()]
    for name, v in rows + [(CENTRE_PRIOR, sal[CENTRE_PRIOR])]:
        lines.append(f"  {name:24s} " + "  ".join(f"{fmt(v.get(k)):>9s}" for k in METRICS))
    return "\n".join(lines)
