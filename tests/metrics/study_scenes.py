"""Studies for the study tests: hand-made trials.csv rows with known answers, and a simulated study (the shipped
study-short-dwell / study-long-dwell scenes, one variant per participant: its own wobble seed and a dwell a little
off the condition's) with a manifest naming them."""

from __future__ import annotations

import csv
from pathlib import Path

import yaml

from hpt4m.resources import SCENES_DIR  # the shipped scene files, as package data

CONDITIONS = {"short": ("study-short-dwell", 1.5), "long": ("study-long-dwell", 3.0)}
OFFSETS = (-0.2, 0.1, 0.2, -0.1, 0.0, 0.15, -0.15, 0.05)  # per participant, s: people dwell a little differently


def write_study(folder: Path, per_condition: int, *, duration: float = 14.0) -> Path:
    """Scene variants and manifest.csv (trial, participant, condition, planned_dwell_s) under `folder`; returns the manifest."""
    folder.mkdir(parents=True, exist_ok=True)
    rows = []
    for cond, (scene, dwell) in CONDITIONS.items():
        base = yaml.safe_load((SCENES_DIR / f"{scene}.yaml").read_text())
        for k in range(per_condition):
            doc = dict(base, name=f"{scene}-p{k + 1}")
            doc["trajectory"] = dict(base["trajectory"], seed=100 + k, duration=duration,
                                     dwell=round(dwell + OFFSETS[k % len(OFFSETS)], 3))
            path = folder / f"{cond}_p{k + 1}.yaml"
            path.write_text(yaml.safe_dump(doc, sort_keys=False))
            rows.append({"trial": path.name, "participant": f"P{k + 1}", "condition": cond,
                         "planned_dwell_s": doc["trajectory"]["dwell"]})
    manifest = folder / "manifest.csv"
    with open(manifest, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]), lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    return manifest


def results_rows(values: dict[str, list[float]]) -> list[dict]:
    """trials.csv rows as `hpt4m batch --manifest` writes them: two instances per trial, mean_visit_s per trial
    split over them (instance rows differ by 0.2 s around the trial's value)."""
    rows = []
    for cond, vals in values.items():
        for k, v in enumerate(vals):
            base = {"trial": f"{cond}_{k}", "participant": f"P{k}", "condition": cond, "status": "ok", "error": "",
                    "duration_s": "14.0", "scanpath_visits": str(5 + k), "head_still": ""}
            rows += [{**base, "instance_id": "0", "mean_visit_s": str(v - 0.1), "dwell_s": str(2 * v)},
                     {**base, "instance_id": "1", "mean_visit_s": str(v + 0.1), "dwell_s": ""}]
    return rows
