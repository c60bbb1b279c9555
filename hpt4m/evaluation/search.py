"""Evaluate the search mission (thesis 4.1) against simulator ground truth.

Truth: an object is discovered when the subject dwelt on it (GroundTruth.looking_at) for at least
`dwell` seconds in one run while it was visible from the head. Predicted instances of the inferred
type are matched to truth objects by world position (within `radius`); discovery precision and recall
compare the predicted discovered set with the true one; `hidden_flagged` says every OOI-type object the
subject never discovered stayed undiscovered in the map and was listed by a subject-lost alert.
"""

from __future__ import annotations

import copy
import time
from dataclasses import dataclass, field
from typing import Optional

import numpy as np
from numpy.typing import NDArray

from ..config import Config
from ..ooi.events import Alert
from ..types import Frame


@dataclass
class TruthRecord:
    """The per-frame ground truth the search metrics need."""

    t: float
    looking_at: Optional[str]
    visible_from_head: dict[str, bool]
    helmet_visible: bool


@dataclass
class TruthObject:
    name: str
    cls: str
    position_world: NDArray[np.float64]  # (3,) in the engine's world frame
    is_ooi: bool


def truth_record(frame: Frame) -> Optional[TruthRecord]:
    tr = frame.truth
    if tr is None:
        return None
    return TruthRecord(float(frame.timestamp), tr.looking_at, {o.name: bool(o.visible_from_head) for o in tr.objects},
                       bool(tr.helmet_visible))


def truth_objects(frame: Frame, T_world_camera: NDArray) -> list[TruthObject]:
    """Truth objects of a frame with positions in the engine's world frame (T_world_camera, 4x4)."""
    T = np.asarray(T_world_camera, dtype=np.float64)
    return [TruthObject(o.name, o.cls, T[:3, :3] @ np.asarray(o.position_camera) + T[:3, 3], o.is_ooi)
            for o in (frame.truth.objects if frame.truth is not None else [])]


def truth_discoveries(records: list[TruthRecord], *, dwell: float = 1.0) -> dict[str, float]:
    """{object name: time its first qualifying dwell reached `dwell` seconds}.

    A run is consecutive frames with looking_at == name and the object visible from the head; its length
    is the time from its first to its last frame plus one frame period.
    """
    out: dict[str, float] = {}
    run_name, run_start, prev_t = None, 0.0, None
    for r in records:
        period = 0.0 if prev_t is None else r.t - prev_t
        name = r.looking_at if r.looking_at and r.visible_from_head.get(r.looking_at, False) else None
        if name != run_name:
            run_name, run_start = name, r.t
        if name is not None and name not in out and r.t - run_start + period >= dwell:
            out[name] = r.t
        prev_t = r.t
    return out


def match_instances(pred: list[NDArray], truth: list[NDArray], radius: float) -> dict[int, int]:
    """Greedy nearest matching {pred index: truth index} of positions within `radius` metres."""
    pairs = sorted((float(np.linalg.norm(p - q)), i, j) for i, p in enumerate(pred) for j, q in enumerate(truth))
    out: dict[int, int] = {}
    used: set[int] = set()
    for d, i, j in pairs:
        if d > radius:
            break
        if i not in out and j not in used:
            out[i] = j
            used.add(j)
    return out


def discovery_precision_recall(pred_disc: set[int], true_disc: set[int], match: dict[int, int]) -> tuple[int, float, float]:
    """(true positives, precision, recall) of the discovered instances (indices) against the truly discovered
    targets (indices), through `match` {instance index: target index}: a discovery is right when its instance is
    matched to a truly discovered target. Nothing discovered where nothing was: precision and recall 1."""
    tp = sum(1 for k in pred_disc if k in match and match[k] in true_disc)
    precision = tp / len(pred_disc) if pred_disc else (1.0 if not true_disc else 0.0)
    recall = tp / len(true_disc) if true_disc else 1.0
    return tp, precision, recall


def search_metrics(stage, records: list[TruthRecord], objects: list[TruthObject], *, dwell: float = 1.0,
                   radius: float = 0.3) -> dict:
    """Metrics of a finished OOIStage run against the truth records and objects."""
    disc = truth_discoveries(records, dwell=dwell)
    by_name = {o.name: o for o in objects}
    classes = [by_name[n].cls for n in disc if n in by_name]
    true_type = max(set(classes), key=classes.count) if classes else None
    omap = stage.map
    insts = omap.instances
    targets = [o for o in objects if o.is_ooi and o.cls == true_type]
    m = match_instances([i.position_world for i in insts], [o.position_world for o in targets], radius)
    pred_disc = {k for k, i in enumerate(insts) if i.discovered_at is not None}
    true_disc = {j for j, o in enumerate(targets) if o.name in disc}
    tp, precision, recall = discovery_precision_recall(pred_disc, true_disc, m)
    alerts = [e for e in omap.events if isinstance(e, Alert)]
    alerted_ids = {u.id for e in alerts for u in e.undiscovered}
    inst_of = {j: insts[k] for k, j in m.items()}
    hidden = [j for j, o in enumerate(targets) if o.name not in disc]
    hidden_rows = []
    for j in hidden:
        inst = inst_of.get(j)
        hidden_rows.append({"name": targets[j].name, "found_as_instance": inst is not None,
                            "state": None if inst is None else inst.state,
                            "in_alert": inst is not None and inst.id in alerted_ids})
    hidden_flagged = bool(hidden_rows) and all(r["found_as_instance"] and r["state"] != "discovered" and r["in_alert"]
                                               for r in hidden_rows)
    return {
        "ooi_type": omap.ooi_type, "true_type": true_type, "type_right": omap.ooi_type == true_type and true_type is not None,
        "evidence": {c: e.to_dict() for c, e in omap.evidence.items()},
        "precision": round(precision, 4), "recall": round(recall, 4),
        "true_positives": tp, "predicted_discovered": len(pred_disc), "truth_discovered": len(true_disc),
        "instances": len(insts), "instances_matched": len(m), "targets": len(targets),
        "discovered_ratio": f"{len(pred_disc)}/{len(insts)}",
        "hidden_flagged": hidden_flagged, "hidden": hidden_rows, "alerts": len(alerts),
        "truth_discoveries": {n: round(t, 3) for n, t in sorted(disc.items())},
        "table": omap.table(),
    }


@dataclass
class SearchRun:
    """What `run_search` returns: the stage (its map holds the outcome), truth, timings."""

    stage: object
    records: list[TruthRecord] = field(default_factory=list)
    objects: list[TruthObject] = field(default_factory=list)
    frames: int = 0
    seconds: float = 0.0
    searches: list = field(default_factory=list)  # every slice search the stage applied (SliceSearchResult), in order
    live: dict = field(default_factory=dict)  # a live run's own figures (hpt4m_app.live.LiveRun.summary); {} synchronous

    @property
    def summary(self) -> dict:
        """How the run went, for the JSON: mode, searches, and a live run's rate and drops."""
        return {"mode": "sync", "searches": len(self.searches),
                "search_frames": [s.frame_index for s in self.searches], **self.live}


def frames_of(source, step: int = 1):
    """The frames of a source, every `step`-th one (seeking past the others: a simulator skips rendering them)."""
    if step <= 1:
        yield from source
        return
    i, n = 0, source.frame_count
    while n is None or i < n:
        source.seek(i)
        f = source.read()
        if f is None:
            return
        yield f
        i += step


def collect_truth(run: SearchRun, frame: Frame, res) -> None:
    """Add one stepped frame's truth record and truth objects to `run`."""
    rec = truth_record(frame)
    if rec is not None:
        run.records.append(rec)
        run.objects = truth_objects(frame, res.T_world_camera)


def run_search(source, config: Config, *, frames: Optional[int] = None, step: int = 1, progress=None) -> SearchRun:
    """Play `source` (every `step`-th frame) through an Engine with a synchronous OOI stage; collect the truth."""
    from ..engine import Engine
    from ..ooi.stage import OOIStage

    config = copy.deepcopy(config)
    config.ooi.stage = False  # the engine's default (async) stage is replaced by a synchronous one
    engine = Engine(config)
    stage = OOIStage(engine.config, thermal=engine.thermal, mode="sync")
    engine.ooi = stage
    run = SearchRun(stage)
    stage.search_log = run.searches
    t0 = time.perf_counter()
    try:
        for frame in frames_of(source, step):
            if frames is not None and run.frames >= frames:
                break
            res = engine.step(frame)
            collect_truth(run, frame, res)
            run.frames += 1
            if progress is not None:
                progress(run.frames, res)
        stage.finish()
    finally:
        stage.close()
    run.seconds = time.perf_counter() - t0
    return run
