"""3D attention-target accuracy against simulator truth: where HPT4M says the subject attends, against where the
true gaze ray meets the world (GroundTruth.gaze_point), on the frames of a fixation.

Two predictions per frame, from the same map:
- `roi` (the headline): the heat-weighted centre of the attended ROI (`thermal.slicing.attended` of the ROIs at
  thermal.slice_percent), the point the engine hands the OOI stage and the one the map's attention is read from;
- `gaze_hit`: the first surface along the evaluated pose's gaze line, within two voxels of it, of the frame's measured
  points (the subject removed) and of every surface the map holds (each voxel's mean observed point): where the
  envelope's centre line meets the map, which is where the map heats most.
The map runs with the configured occlusion option and mode. Errors and their summary: hpt4m.metrics.target.
"""

from __future__ import annotations

import copy
from typing import Callable, Iterable, Optional, Sequence

import numpy as np
from numpy.typing import NDArray

from ..config import Config
from ..geometry import transform_points
from ..metrics.attention import MetricParams
from ..metrics.target import ANCHOR, WITHIN_M, fixation_mask, summarize_errors, target_errors
from ..thermal import ThermalMap
from ..thermal.envelope import gaze_offsets
from ..thermal.slicing import attended
from ..types import Frame

PREDICTIONS = ("roi", "gaze_hit")
# the gaze line meets a surface it passes this many voxels from: the camera sees an object from another side than the
# head does, so the surface nearest the head's line is often a voxel or more off it
HIT_RADIUS_VOXELS = 2.0
DEFINITIONS = {
    "roi": "heat-weighted centre of the attended ROI (the cluster of the configured slice taking most of this "
           "frame's heating), world frame: the point the map says is attended",
    "gaze_hit": "the first surface along the evaluated pose's gaze line (within two voxels of it, in front of the head "
                "and within thermal.max_range) "
                "of the frame's measured points (the subject removed) and the map's voxels (their mean observed "
                "points): where the envelope's centre line, which heats most, meets the map",
    "truth": "where the true gaze ray (head centre along head +x) first meets the static world (GroundTruth.gaze_point)",
    "distance_m": "3D distance between the prediction and the truth",
    "angle_deg": "angle between the directions from the true head centre to the prediction and to the truth",
    "frames": "frames of a fixation: the evaluated pose's gaze turning slower than fixation_below_deg_s over "
              "speed_window_s (the gaze-hit filter of hpt4m.metrics.attention), with a true target",
    "coverage": "share of those frames with a prediction (no ROI, or no point on the gaze line, is a miss)",
}


def gaze_first_surface(points: NDArray, origin: NDArray, direction: NDArray, *, radius: float,
                       min_range: float = 0.1, max_range: float = np.inf) -> Optional[NDArray]:
    """(3,) where the ray origin + t * direction meets the first surface of `points` (N, 3): of the points within
    `radius` of the line and min_range < t <= max_range, those within `radius` of the nearest along it (the first
    surface), and of them the one closest to the line, taken onto the line at its distance along it (on a surface met
    at a grazing angle the first point in the tube lies well before the hit; the one nearest the line does not).
    None when no point is that close to the line."""
    if len(points) == 0:
        return None
    t, r2 = gaze_offsets(points, origin, direction)
    ok = (t > min_range) & (t <= max_range) & (r2 <= radius * radius)
    if not ok.any():
        return None
    idx = np.flatnonzero(ok)
    first = idx[t[idx] <= t[idx].min() + radius]
    i = first[np.argmin(r2[first])]
    d = np.asarray(direction, dtype=np.float64)
    return np.asarray(origin, dtype=np.float64) + float(t[i]) * d / np.linalg.norm(d)


class _Run:
    """One pose's map and its per-frame record."""

    def __init__(self, cfg: Config, pose: str, tracker):
        self.cfg, self.pose, self.tracker = cfg, pose, tracker
        self.map = ThermalMap(cfg.thermal, cfg.camera)
        self.t: list[float] = []
        self.gaze: list[NDArray] = []
        self.pred = {k: [] for k in PREDICTIONS}

    def step(self, f: Frame, T_world_camera: NDArray) -> None:
        truth = f.truth
        if self.pose == "truth":
            T = truth.T_camera_head
        else:
            r = self.tracker.update(f)
            T = None if r.pose is None else r.pose.T_camera_head
        u = self.map.update(f, T)
        nan = np.full(3, np.nan)
        self.t.append(float(f.timestamp))
        if T is None:
            self.gaze.append(nan)
            for k in PREDICTIONS:
                self.pred[k].append(nan)
            return
        T_wh = T_world_camera @ np.asarray(T, dtype=np.float64)
        g = T_wh[:3, 0] / np.linalg.norm(T_wh[:3, 0])
        self.gaze.append(g)
        roi = attended(self.map.rois_at(self.cfg.thermal.slice_percent))
        self.pred["roi"].append(nan if roi is None else np.asarray(roi.centroid_world, dtype=np.float64))
        # the frame's points and the map's memory of the surfaces (each voxel's mean observed point): the camera,
        # behind the subject, often sees the looked-at surface only in frames before the subject stood in front of it
        mem, _, _ = self.map.voxels(min_heat=-1.0)
        pts = np.concatenate([np.asarray(u.points_world, dtype=np.float32).reshape(-1, 3), mem])
        # no farther than the envelope reaches (thermal.max_range): the map heats nothing beyond it
        hit = gaze_first_surface(pts, T_wh[:3, 3], g, radius=HIT_RADIUS_VOXELS * self.cfg.thermal.voxel_size,
                                 max_range=self.cfg.thermal.max_range)
        self.pred["gaze_hit"].append(nan if hit is None else hit)


def evaluate_target(frames: Iterable[Frame], cfg: Config, *, poses: Sequence[str] = ("truth", "tracked"),
                    tracker=None, params: Optional[MetricParams] = None,
                    progress: Optional[Callable[[], None]] = None) -> dict:
    """Run one map per pose over `frames` (with .truth) and measure the attended point against the truly fixated
    one on the fixation frames. Returns {"pose": {pose: {"roi": summary, "gaze_hit": summary, ...}}, ...}."""
    p = params or MetricParams()
    runs = {}
    for pose in poses:
        if pose not in ("truth", "tracked"):
            raise ValueError(f"pose must be 'truth' or 'tracked', got {pose!r}")
        if pose == "tracked" and tracker is None:
            from ..tracking import make_tracker

            tracker = make_tracker(cfg.tracker)
        runs[pose] = _Run(copy.deepcopy(cfg), pose, tracker if pose == "tracked" else None)
    true_pts, eyes, objs = [], [], []
    n = 0
    for f in frames:
        truth = f.truth
        if truth is None:
            continue
        n += 1
        T_wc = np.asarray(f.T_world_camera if f.T_world_camera is not None else truth.T_world_camera, dtype=np.float64)
        eyes.append(transform_points(T_wc, truth.T_camera_head[:3, 3][None])[0])
        gp = getattr(truth, "gaze_point", None)
        true_pts.append(np.full(3, np.nan) if gp is None else transform_points(T_wc, np.asarray(gp)[None])[0])
        objs.append(getattr(truth, "gaze_object", None))
        for r in runs.values():
            r.step(f, T_wc)
        if progress is not None:
            progress()
    true_a, eye_a = np.asarray(true_pts).reshape(-1, 3), np.asarray(eyes).reshape(-1, 3)
    has_truth = np.isfinite(true_a).all(axis=1)
    out = {"frames": n, "frames_with_true_target": int(has_truth.sum()), "params": p.to_dict(),
           "occlusion": cfg.thermal.occlusion, "mode": cfg.thermal.mode, "slice_percent": cfg.thermal.slice_percent,
           "within_m": WITHIN_M, "anchor": ANCHOR, "definitions": DEFINITIONS, "pose": {}}
    if n and not has_truth.any():
        out["note"] = "no true target in these frames (a recording made before GroundTruth.gaze_point was recorded)"
    for pose, r in runs.items():
        t = np.asarray(r.t)
        fix = fixation_mask(t, np.asarray(r.gaze).reshape(-1, 3), p) & has_truth
        res = {"fixation_frames": int(fix.sum()),
               "fixation_share": round(float(fix.sum()) / max(int(has_truth.sum()), 1), 4),
               "true_target_on_object_share": _on_object_share([o for o, m in zip(objs, fix) if m])}
        on_obj = np.array([o is not None for o in objs], dtype=bool)
        for k in PREDICTIONS:
            pred_all = np.asarray(r.pred[k]).reshape(-1, 3)
            d, a = target_errors(pred_all, true_a, eye_a)
            res[k] = summarize_errors(d[fix], a[fix], frames=int(fix.sum()))
            # the same on the frames whose true target lies on an object: a head ray aimed at a thin object's centre
            # (a drill's bounding box) can pass it and meet the table behind, where no map would put the attention
            res[k]["on_object"] = summarize_errors(d[fix & on_obj], a[fix & on_obj], frames=int((fix & on_obj).sum()))
        out["pose"][pose] = res
    return out


def _on_object_share(objs: list) -> Optional[float]:
    """Share of the fixation frames whose true target lies on an object (not on the table, floor or a wall)."""
    return round(sum(o is not None for o in objs) / len(objs), 4) if objs else None


def targets_met(res: dict, *, median_m: float, median_deg: float, within_share: Optional[float] = None,
                pose: str = "tracked", prediction: str = "roi") -> Optional[bool]:
    """Whether the summary of `pose`/`prediction` meets the issue's targets; None when it has no figures."""
    s = res.get("pose", {}).get(pose, {}).get(prediction)
    if not s or s.get("median_m") is None:
        return None
    ok = s["median_m"] <= median_m and s["median_deg"] <= median_deg
    return bool(ok and (within_share is None or s["within_share"] >= within_share))
