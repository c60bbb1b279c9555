"""Evaluate clustered-OOI discrimination (thesis 4.3, Table 1) against simulator ground truth.

Per dwell episode (a run of GroundTruth.looking_at on one object lasting at least `min_dwell`), the
frames from `settle` seconds into it are sampled; at each the subject's object is compared with the class
chosen by (i) slice search over the thermal map (the level and class ooi.slice_select picks), (ii) the 100% slice alone (the
whole envelope: what a non-thermal accumulated map gives) and (iii) the instantaneous ROI (the current
gaze envelope only: non-temporal, non-thermal). An episode's choice per method is the majority over its
samples; accuracy is over episodes. The Table-1 style table is the mean score of each class at each
slice level while the subject looks at one object.
"""

from __future__ import annotations

import copy
import time
from collections import Counter
from dataclasses import dataclass, field
from typing import Optional, Sequence

import numpy as np

from ..config import Config
from ..ooi.slice_search import best_class, slice_search

METHODS = ("slice_search", "slice_100", "instant_roi")


@dataclass
class Sample:
    """One sampled frame of an episode."""

    frame_index: int
    target_cls: str
    chosen: dict[str, Optional[str]]  # method -> chosen class (None: nothing classified)
    level_scores: dict[float, dict[str, float]]  # slice level -> class scores of its hottest ROI
    best_level: Optional[float] = None


@dataclass
class Episode:
    target: str  # instance name
    target_cls: str
    start: float
    end: float
    samples: list[Sample] = field(default_factory=list)
    current: list[Optional[str]] = field(default_factory=list)  # per frame from `settle` on: the OOI stage's current instance's class

    def chosen(self, method: str) -> Optional[str]:
        votes = Counter(s.chosen[method] for s in self.samples if s.chosen[method] is not None)
        return votes.most_common(1)[0][0] if votes else None


def episodes_from_truth(looking: Sequence[tuple[float, Optional[str]]], *, min_dwell: float = 2.0) -> list[tuple[str, float, float]]:
    """(name, start s, end s) of the runs of one looking_at value lasting >= min_dwell (from (t, looking_at) pairs)."""
    out, name, start, last = [], None, 0.0, 0.0
    for t, la in list(looking) + [(float("inf"), None)]:
        if la != name:
            if name is not None and last - start >= min_dwell:
                out.append((name, start, last))
            name, start = la, t
        last = t
    return out


def clustered_metrics(episodes: list[Episode], levels: Sequence[float], methods: Sequence[str] = METHODS) -> dict:
    """Accuracy per method over episodes (and over samples), and the Table-1 style table per target class.
    Methods not in `methods` (not run: the live run has no instantaneous ROI) get None."""
    eps = [e for e in episodes if e.samples]
    acc = {m: (sum(e.chosen(m) == e.target_cls for e in eps) / len(eps) if eps and m in methods else None) for m in METHODS}
    samples = [s for e in eps for s in e.samples]
    acc_s = {m: (sum(s.chosen[m] == s.target_cls for s in samples) / len(samples) if samples and m in methods else None)
             for m in METHODS}
    tables: dict[str, dict[str, dict[str, float]]] = {}
    for cls in sorted({s.target_cls for s in samples}):
        rows: dict[str, dict[str, float]] = {}
        mine = [s for s in samples if s.target_cls == cls]
        classes = sorted({c for s in mine for sc in s.level_scores.values() for c in sc})
        for c in classes:
            rows[c] = {}
            for lv in levels:
                vals = [s.level_scores[lv].get(c, 0.0) for s in mine if lv in s.level_scores]
                rows[c][f"{lv:g}"] = round(float(np.mean(vals)), 4) if vals else None
        tables[cls] = rows
    level_wins = Counter(f"{s.best_level:g}" for s in samples if s.best_level is not None)
    return {
        "episodes": len(eps), "samples": len(samples),
        "accuracy": {m: None if v is None else round(v, 4) for m, v in acc.items()},
        "sample_accuracy": {m: None if v is None else round(v, 4) for m, v in acc_s.items()},
        "per_episode": [{"target": e.target, "cls": e.target_cls, "start": round(e.start, 2), "end": round(e.end, 2),
                         "samples": len(e.samples), **{m: e.chosen(m) for m in METHODS}} for e in eps],
        "best_level_counts": dict(level_wins),
        "current_instance": current_instance_metrics(episodes),
        "samples_detail": [{"frame": s.frame_index, "target": s.target_cls, "best_level": s.best_level, **s.chosen,
                            "levels": {f"{lv:g}": {c: round(v, 4) for c, v in sc.items()} for lv, sc in s.level_scores.items()}}
                           for s in samples],
        "table": tables,
    }


def current_instance_metrics(episodes: list[Episode]) -> Optional[dict]:
    """Over the dwell frames the live OOI stage saw (from `settle` on): the share where the current instance is of
    the looked-at object's class, of another class, or where none is current (None without stage frames)."""
    pairs = [(e.target_cls, c) for e in episodes for c in e.current]
    if not pairs:
        return None
    n = len(pairs)
    return {"frames": n, "target": round(sum(c == t for t, c in pairs) / n, 4),
            "other": round(sum(c is not None and c != t for t, c in pairs) / n, 4),
            "none": round(sum(c is None for _, c in pairs) / n, 4)}


def format_table(rows: dict[str, dict[str, float]], levels: Sequence[float], target: str) -> str:
    """Thesis Table 1 layout: one row per class, one column per slice level (ascending)."""
    lv = sorted(levels)
    head = f"{'Current OOI=' + target:<28}" + "".join(f"{f'{x:g}%':>9}" for x in lv)
    lines = [head]
    for c, vals in rows.items():
        lines.append(f"{c:<28}" + "".join(f"{(vals.get(f'{x:g}') or 0.0):>9.4f}" for x in lv))
    return "\n".join(lines)


def _snap_objects(objects: Optional[tuple], frame, res, cfg: Config) -> tuple:
    """(pass pose, pass candidates, candidates in this view): a new candidate pass when there is none or the camera
    has moved ooi.candidate_move / turned ooi.candidate_turn_deg since; else the pass re-projected into this view."""
    from ..geometry import rotation_angle
    from ..ooi.candidates import find_candidates, reproject_candidates
    from ..ooi.stage import candidate_params

    T = np.asarray(res.T_world_camera, dtype=np.float64)
    if objects is not None:
        T0, cands = objects[0], objects[1]
        if np.array_equal(T, T0):
            return objects
        if (np.linalg.norm(T[:3, 3] - T0[:3, 3]) < cfg.ooi.candidate_move
                and np.degrees(rotation_angle(T[:3, :3], T0[:3, :3])) < cfg.ooi.candidate_turn_deg):
            return T0, cands, reproject_candidates(cands, T, frame.intrinsics, voxel=cfg.ooi.candidate_voxel)
    cands = find_candidates(frame, T, T_camera_head=res.pose.T_camera_head,
                            params=candidate_params(cfg.ooi, cfg.thermal.body_radius))
    return T, cands, cands


LIVE_METHODS = ("slice_search", "slice_100")  # what the live stage's own searches give (no instantaneous ROI)


@dataclass
class LiveFrame:
    """One frame of a live run, as the clustered evaluation needs it."""

    t: float
    looking_at: Optional[str]
    current: Optional[str]  # the class of the instance the OOI stage marks current (None: none)


def live_episodes(frames: Sequence[LiveFrame], cls_of: dict[str, str], searches: Sequence, *, min_dwell: float = 2.0,
                  settle: float = 1.5) -> list[Episode]:
    """Episodes of a live run: the dwells of the truth (`min_dwell` long), each with the stage's current instance per
    frame and, as samples, the slice searches the stage itself ran on frames from `settle` on (its 100% level is
    the slice_100 choice). The searches are the stage's: as many as the live pipeline managed, at its frames."""
    episodes = []
    for name, start, end in episodes_from_truth([(f.t, f.looking_at) for f in frames], min_dwell=min_dwell):
        if name not in cls_of:
            continue
        e = Episode(name, cls_of[name], start, end)
        e.current = [f.current for f in frames if start + settle <= f.t <= end]
        for res in searches:
            if start + settle <= res.timestamp <= end:
                s100 = next((lv for lv in res.levels if lv.level == 100.0), None)
                e.samples.append(Sample(res.frame_index, e.target_cls,
                                        {"slice_search": res.best_class, "slice_100": s100.best[0] if s100 else None,
                                         "instant_roi": None},
                                        {lv.level: lv.scores for lv in res.levels if lv.scores}, res.best_level))
        episodes.append(e)
    return episodes


def run_clustered(source, config: Config, *, classifier=None, frames: Optional[int] = None, min_dwell: float = 2.0,
                  settle: float = 1.5, every: int = 5, step: int = 1, masked: Optional[bool] = None,
                  reset_each_dwell: bool = False, stage: bool = True) -> tuple[list[Episode], float]:
    """Play `source` (every `step`-th frame) through an Engine, sampling dwell frames; returns (episodes, seconds).

    stage: also run the engine's live OOI stage (in the frame loop, as ooi.search_mode sync) and record, for every
    dwell frame from `settle` on, the class of the instance it marks current (Episode.current).

    reset_each_dwell: forget the heat when the subject turns to a new object (a diagnostic: it shows what slice
    search does on a map holding one dwell, apart from the heat earlier dwells leave on neighbouring objects).
    """
    from ..engine import Engine
    from ..ooi.classify import make_classifier
    from .search import frames_of
    from ..thermal import ThermalMap

    cfg = copy.deepcopy(config)
    clf = classifier if classifier is not None else make_classifier(cfg.ooi)
    levels = tuple(float(x) for x in cfg.ooi.slice_levels)
    if 100.0 not in levels:
        levels = (100.0,) + levels
    masked = cfg.ooi.search_masked if masked is None else masked
    cfg.ooi.stage = stage  # the samples below come from this evaluation's own searches; the stage is judged apart
    cfg.ooi.search_mode = "sync"
    engine = Engine(cfg)
    inst_cfg = copy.deepcopy(cfg.thermal)
    inst_cfg.mode = "instant"
    instant = ThermalMap(inst_cfg, cfg.camera)
    t0 = time.perf_counter()
    looking: list[tuple[float, Optional[str]]] = []
    cls_of: dict[str, str] = {}
    episodes: list[Episode] = []
    cur: Optional[Episode] = None
    objects = None  # (T_world_camera of the pass, its candidates)
    n = 0
    for frame in frames_of(source, step):
        if frames is not None and n >= frames:
            break
        n += 1
        res = engine.step(frame)
        tr = frame.truth
        if tr is None:
            continue
        for o in tr.objects:
            cls_of[o.name] = o.cls
        la = tr.looking_at
        looking.append((frame.timestamp, la))
        if la is None or la not in cls_of:
            cur = None
            continue
        if cur is None or cur.target != la:
            cur = Episode(la, cls_of[la], frame.timestamp, frame.timestamp)
            episodes.append(cur)
            if reset_each_dwell:
                engine.reset_map()
        cur.end = frame.timestamp
        if stage and frame.timestamp - cur.start >= settle:
            now = [i.cls for i in engine.ooi.map.instances_all if i.is_current]
            cur.current.append(now[0] if now else None)
        if frame.timestamp - cur.start < settle or (frame.index // max(step, 1)) % every or res.pose is None:
            continue
        if cfg.ooi.snap_to_objects:  # the agent's object candidates: once for a still camera, anew as it moves
            objects = _snap_objects(objects, frame, res, cfg)
        search = slice_search(engine.thermal.slice_view(), frame.color, clf, levels=levels, masked=masked,
                              objects=None if objects is None else objects[2],
                              frame_index=frame.index, timestamp=frame.timestamp, select=cfg.ooi.slice_select,
                              confident=cfg.ooi.confident_score, context=cfg.ooi.crop_context)
        s100 = next(lv for lv in search.levels if lv.level == 100.0)
        instant.update(frame, res.pose.T_camera_head)
        ins = slice_search(instant.slice_view(), frame.color, clf, levels=(100.0,), masked=masked, context=cfg.ooi.crop_context)
        cur.samples.append(Sample(frame.index, cur.target_cls,
                                  {"slice_search": search.best_class, "slice_100": s100.best[0], "instant_roi": ins.best_class},
                                  {lv.level: lv.scores for lv in search.levels if lv.scores}, search.best_level))
    keep = {(name, round(s, 3)) for name, s, _ in episodes_from_truth(looking, min_dwell=min_dwell)}
    episodes = [e for e in episodes if (e.target, round(e.start, 3)) in keep]
    return episodes, time.perf_counter() - t0


__all__ = ["run_clustered", "live_episodes", "LiveFrame", "LIVE_METHODS", "clustered_metrics", "current_instance_metrics", "format_table", "episodes_from_truth", "Episode", "Sample",
           "METHODS", "best_class"]
