"""The attention metrics of a simulated trial against its ground truth (the true dwell intervals per object).

Truth visits come from the trace's truth_looking_at column (the object the subject looks at while it is
visible from the head), cut into visits exactly as the instances' are. Instances are matched to truth
objects by world position (greedy nearest within `radius`).
"""

from __future__ import annotations

from typing import Optional

import numpy as np

from ..evaluation.search import match_instances
from .attention import MetricParams, aoi_figures, instance_metrics, visits
from .trial import Trial


def truth_check(trial: Trial, params: Optional[MetricParams] = None, *, radius: float = 0.3,
                attention: str = "gaze") -> dict:
    """Per truth object with a true visit: its true figures, its matched instance's, and the errors; plus the
    largest errors and whether the targets hold (dwell and first attention within 0.5 s, visits exact)."""
    if not trial.has_truth:
        return {"objects": [], "note": "no ground truth in this trial"}
    p = params or MetricParams.of(trial, attention)
    objs = trial.meta["truth_objects"]
    insts = instance_metrics(trial, p)
    m = match_instances([np.asarray([r["x"], r["y"], r["z"]]) for r in insts],
                        [np.asarray(o["position_world"]) for o in objs], radius)
    inst_of = {j: insts[k] for k, j in m.items()}
    looking = np.array(trial.truth_looking_at, dtype=object)
    rows = []
    for j, o in enumerate(objs):
        vis = visits(trial.t, looking == o["name"], trial.period, gap=p.gap, min_visit=p.min_visit)
        if not vis:
            continue
        true = aoi_figures(vis, trial.t0)
        inst = inst_of.get(j)
        row = {"name": o["name"], "cls": o["cls"], "truth": {**true, "visit_intervals": [
            (round(a - trial.t0, 3), round(b - trial.t0, 3)) for a, b in vis]}, "instance": None}
        if inst is not None:
            row["instance"] = {k: inst[k] for k in ("id", "cls", "first_attention_s", "dwell_s", "visits", "visit_intervals")}
            row["dwell_error_s"] = round(inst["dwell_s"] - true["dwell_s"], 3)
            fa = inst["first_attention_s"]
            row["first_attention_error_s"] = None if fa is None else round(fa - true["first_attention_s"], 3)
            row["visits_error"] = inst["visits"] - true["visits"]
        rows.append(row)

    def worst(key):
        vals = [abs(r[key]) for r in rows if r.get(key) is not None]
        return max(vals) if vals else None

    ok = bool(rows) and all(r["instance"] is not None and abs(r["dwell_error_s"]) <= 0.5 and
                            r["first_attention_error_s"] is not None and abs(r["first_attention_error_s"]) <= 0.5 and
                            r["visits_error"] == 0 for r in rows)
    return {"objects": rows, "matched": sum(r["instance"] is not None for r in rows), "attended_truth": len(rows),
            "max_dwell_error_s": worst("dwell_error_s"), "max_first_attention_error_s": worst("first_attention_error_s"),
            "visits_exact": all(r.get("visits_error") == 0 for r in rows) if rows else None,
            "targets_met": ok, "params": p.to_dict(), "radius_m": radius}
