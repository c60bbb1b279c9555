"""The merged table of many trials: one row per trial and instance (trials.csv of `hpt4m batch`)."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Optional, Union

from .attention import MetricParams, instance_metrics, trial_metrics
from .trial import load_trial

TRIAL_COLUMNS = ("trial", "source", "status", "error", "frames", "duration_s", "pose_rate", "ooi_type", "type_settled_s",
                 "discovered", "instances", "coverage_percent", "head_still", "head_fast", "alerts")
INSTANCE_COLUMNS = ("instance_id", "instance_number", "cls", "of_type", "first_seen_s", "first_attention_s", "dwell_s", "visits",
                    "mean_visit_s", "revisits", "discovery_s", "state_end")


def trial_rows(name: str, run_dir: Optional[Union[str, Path]], *, source: str = "", error: str = "",
               attention: str = "gaze") -> list[dict]:
    """The rows of one trial: one per instance (one with empty instance columns when it has none); a failed trial
    (error given, or a run folder that does not load) gets one row with its error."""
    if error or run_dir is None:
        return [{"trial": name, "source": source, "status": "failed", "error": error}]
    trial = load_trial(run_dir)
    p = MetricParams.of(trial, attention)
    tm = trial_metrics(trial, p)
    base = {"trial": name, "source": tm["source"] or source, "status": "ok", "error": "",
            **{k: tm[k] for k in ("frames", "duration_s", "pose_rate", "ooi_type", "type_settled_s", "discovered",
                                  "instances", "coverage_percent", "alerts")},
            "head_still": tm["head_motion"]["still"], "head_fast": tm["head_motion"]["fast"]}
    insts = instance_metrics(trial, p)
    if not insts:
        return [base]
    return [{**base, "instance_id": r["id"], "instance_number": r["number"], **{k: r[k] for k in INSTANCE_COLUMNS[2:]}} for r in insts]


def write_trials_csv(path: Union[str, Path], rows: list[dict]) -> None:
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=TRIAL_COLUMNS + INSTANCE_COLUMNS, lineterminator="\n")
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if r.get(k) is None else r.get(k, "")) for k in TRIAL_COLUMNS + INSTANCE_COLUMNS})
