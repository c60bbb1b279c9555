"""The attention metrics of a simulated trial against its ground truth (the true dwell intervals per object).

Truth visits come from the trace's truth_looking_at column (the object the subject looks at while it is
visible from the head), cut into visits exactly as the instances' are. Instances are matched to truth
objects by world position (greedy nearest within `radius`).
"""

from __future__ import annotations

from typing import Optional

import numpy as np

from ..evaluation.search import TruthRecord, discovery_precision_recall, match_instances, truth_discoveries
from .attention import MetricParams, aoi_figures, instance_metrics, visits
from .trial import Trial


def truth_check(trial: Trial, params: Optional[MetricParams] = None, *, radius: float = 0.3,
                attention: str = "gaze") -> dict:
    """Per truth object (every one, `attended` False where the subject never looked at it): its true figures, its
    matched instance's, and, for an attended one, the errors; plus the largest errors and whether the targets hold
    over the attended objects (dwell and first attention within 0.5 s, visits exact)."""
    if not trial.has_truth:
        return {"objects": [], "note": "no ground truth in this trial"}
    p = params or MetricParams.of(trial, attention)
    objs = trial.meta["truth_objects"]
    insts = instance_metrics(trial, p)
    m = match_instances([np.asarray([r["x"], r["y"], r["z"]]) for r in insts],
                        [np.asarray(o["position_world"]) for o in objs], radius)
    inst_of = {j: insts[k] for k, j in m.items()}
    looking = np.array(trial.truth_looking_at, dtype=object)
    every = []
    for j, o in enumerate(objs):
        vis = visits(trial.t, looking == o["name"], trial.period, gap=p.gap, min_visit=p.min_visit)
        true = aoi_figures(vis, trial.t0)
        inst = inst_of.get(j)
        row = {"name": o["name"], "cls": o["cls"], "is_ooi": bool(o.get("is_ooi")), "attended": bool(vis),
               "truth": {**true, "visit_intervals": [(round(a - trial.t0, 3), round(b - trial.t0, 3)) for a, b in vis]},
               "instance": None}
        if inst is not None:
            row["instance"] = {k: inst[k] for k in ("id", "number", "name", "cls", "first_attention_s", "dwell_s", "visits",
                                                    "visit_intervals", "state_end")}
        if inst is not None and vis:  # the errors of an object the subject never looked at say nothing
            row["dwell_error_s"] = round(inst["dwell_s"] - true["dwell_s"], 3)
            fa = inst["first_attention_s"]
            row["first_attention_error_s"] = None if fa is None else round(fa - true["first_attention_s"], 3)
            row["visits_error"] = inst["visits"] - true["visits"]
        every.append(row)
    rows = [r for r in every if r["attended"]]  # the targets are about the objects the subject looked at

    def worst(key):
        vals = [abs(r[key]) for r in rows if r.get(key) is not None]
        return max(vals) if vals else None

    ok = bool(rows) and all(r["instance"] is not None and abs(r["dwell_error_s"]) <= 0.5 and
                            r["first_attention_error_s"] is not None and abs(r["first_attention_error_s"]) <= 0.5 and
                            r["visits_error"] == 0 for r in rows)
    return {"objects": every, "search": _search(trial, objs, insts, radius), "matched": sum(r["instance"] is not None for r in rows), "attended_truth": len(rows),
            "max_dwell_error_s": worst("dwell_error_s"), "max_first_attention_error_s": worst("first_attention_error_s"),
            "visits_exact": all(r.get("visits_error") == 0 for r in rows) if rows else None,
            "targets_met": ok, "params": p.to_dict(), "radius_m": radius}


def _search(trial: Trial, objs: list[dict], insts: list[dict], radius: float) -> dict:
    """Discoveries against truth, as `eval search` counts them (hpt4m.evaluation.search): a target is a true OOI of
    the true type (the class most truly discovered objects have), truly discovered when the subject's look at it
    (visible from the head) first lasted the run's dwell_time; precision and recall of the type's discovered
    instances matched to them by position."""
    dwell = float(trial.meta.get("params", {}).get("dwell_time", 1.0))
    records = [TruthRecord(float(t), la or None, {la: True} if la else {}, True)  # the trace keeps visible looks only
               for t, la in zip(trial.t, trial.truth_looking_at)]
    disc = truth_discoveries(records, dwell=dwell)
    cls_of = {o["name"]: o["cls"] for o in objs}
    classes = [cls_of[n] for n in disc if n in cls_of]
    true_type = max(sorted(set(classes)), key=classes.count) if classes else None
    targets = [o for o in objs if o.get("is_ooi") and o["cls"] == true_type]
    typed = [r for r in insts if r["of_type"]]
    m = match_instances([np.asarray([r["x"], r["y"], r["z"]]) for r in typed],
                        [np.asarray(o["position_world"]) for o in targets], radius)
    pred = {k for k, r in enumerate(typed) if r["discovery_s"] is not None}
    true = {j for j, o in enumerate(targets) if o["name"] in disc}
    tp, precision, recall = discovery_precision_recall(pred, true, m)
    return {"true_type": true_type, "type_right": true_type is not None and trial.meta.get("ooi_type") == true_type,
            "precision": round(precision, 4), "recall": round(recall, 4), "true_positives": tp,
            "predicted_discovered": len(pred), "truth_discovered": len(true), "targets": len(targets),
            "dwell_time_s": dwell, "true_discoveries": {n: round(t - trial.t0, 3) for n, t in sorted(disc.items())}}
