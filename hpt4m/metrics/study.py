"""Studies: many trials with their participants and conditions; per-condition summaries and tests between them.

A manifest (CSV or YAML) names each trial (column `trial`: a recording path or a synthetic: URI; relative paths
from the manifest's folder) and any columns to carry with it (`participant`, `condition`, age, ...).
`hpt4m batch --manifest` copies them into trials.csv; `hpt4m study` reads trials.csv back, reduces it to one row
per trial (`trial_table`: the trial's own figures, the mean of its instances' figures, its scanpath's), and
compares the conditions (`compare`): per condition n, mean, SD, median, range; between two conditions Welch's
t-test with Cohen's d and the 95% CI of the difference (`pingouin.ttest`, correction=True), between more a Welch
ANOVA with partial eta squared (`pingouin.welch_anova`). A condition with fewer than two trials is described
but left out of the test (a single value has no spread to test against), with a note that says so.
"""

from __future__ import annotations

import csv
import math
import warnings
from pathlib import Path
from typing import Optional, Sequence, Union

import numpy as np

from ..errors import ConfigError, RunFolderError

TRIAL_KEYS = ("trial", "path", "source")  # the manifest's trial column: the first of these it has
# per-trial figures of trials.csv that a study compares (trial-level columns, the same on each of its rows)
TRIAL_METRICS = ("duration_s", "pose_rate", "discovered", "instances", "coverage_percent", "head_still", "head_fast",
                 "alerts", "scanpath_visits", "scanpath_revisits", "stationary_entropy_bits", "transition_entropy_bits",
                 "scanpath_mean_visit_s")
# per-instance figures, reduced to the trial's mean over its instances with a value (sum for visits)
INSTANCE_METRICS = {"dwell_s": "mean", "mean_visit_s": "mean", "first_attention_s": "mean", "visits": "sum",
                    "revisits": "sum", "discovery_s": "mean"}
METRIC_LABELS = {"dwell_s": "dwell per instance (s)", "mean_visit_s": "mean visit per instance (s)",
                 "first_attention_s": "first attention (s)", "visits": "visits (all instances)",
                 "revisits": "revisits (all instances)", "discovery_s": "time to discovery (s)",
                 "scanpath_mean_visit_s": "scanpath mean visit (s)"}


def read_manifest(path: Union[str, Path]) -> list[dict]:
    """The manifest's rows as dicts with "trial" (resolved: a path from the manifest's folder, a URI as given) and
    every other column as given; "row" is its row number (from 1). ConfigError for a file that is not a manifest."""
    import yaml

    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"--manifest {p}: no such file (a CSV or YAML list of trials with a `trial` column)")
    if p.suffix.lower() in (".yaml", ".yml"):
        try:
            doc = yaml.safe_load(p.read_text())
        except yaml.YAMLError as e:
            raise ConfigError(f"--manifest {p}: not YAML: {e}") from None
        rows = doc.get("trials") if isinstance(doc, dict) else doc
        if not isinstance(rows, list) or not all(isinstance(r, dict) for r in rows):
            raise ConfigError(f"--manifest {p}: expected a list of mappings (or trials: [...]), one per trial, "
                              f"each with a `trial` key; got {type(rows).__name__}")
        rows = [{str(k): "" if v is None else v for k, v in r.items()} for r in rows]
    else:
        with open(p, newline="") as fh:
            rows = [dict(r) for r in csv.DictReader(fh)]
        if rows and None in rows[0]:
            raise ConfigError(f"--manifest {p}: a row has more cells than the header")
    if not rows:
        raise ConfigError(f"--manifest {p}: no trials in it")
    key = next((k for k in TRIAL_KEYS if k in rows[0]), None)
    if key is None:
        raise ConfigError(f"--manifest {p}: no trial column; expected one of {', '.join(TRIAL_KEYS)}, "
                          f"got {', '.join(rows[0])}")
    out = []
    for k, r in enumerate(rows, 1):
        t = str(r.pop(key) or "").strip()
        if t and ":" not in t.split("/")[0] and not Path(t).is_absolute():  # synthetic:NAME and URIs stay as they are
            t = str((p.parent / t).resolve())
        out.append({"row": k, "trial": t, **{c: str(v) for c, v in r.items()}})
    return out


def manifest_columns(rows: Sequence[dict]) -> list[str]:
    """The carried columns, in the manifest's order (participant and condition first when present)."""
    cols = list(dict.fromkeys(c for r in rows for c in r if c not in ("row", "trial")))
    return [c for c in ("participant", "condition") if c in cols] + [c for c in cols if c not in ("participant", "condition")]


def _num(v) -> Optional[float]:
    if v is None or v == "":
        return None
    if isinstance(v, bool):
        return float(v)
    try:
        x = float(v)
    except (TypeError, ValueError):
        return {"true": 1.0, "false": 0.0}.get(str(v).lower())
    return x if math.isfinite(x) else None


def trial_table(rows: Sequence[dict], by: str) -> tuple[list[dict], list[dict]]:
    """trials.csv rows -> (one dict per ok trial: trial, `by`, every metric (None: not measured), the trials left
    out: trial and why)."""
    trials: dict[str, list[dict]] = {}
    for r in rows:
        trials.setdefault(r["trial"], []).append(r)
    out, left = [], []
    for name, rs in trials.items():
        first = rs[0]
        if first.get("status") != "ok":
            left.append({"trial": name, "why": f"failed: {first.get('error') or 'no run folder'}"})
            continue
        if by not in first:
            raise ConfigError(f"--by {by}: trials.csv has no such column (it has {', '.join(first)}); run "
                              "`hpt4m batch --manifest` with a manifest that has it")
        if first.get(by, "") == "":
            left.append({"trial": name, "why": f"no {by} in the manifest"})
            continue
        t = {"trial": name, by: first[by], **{k: _num(first.get(k)) for k in TRIAL_METRICS}}
        for k, how in INSTANCE_METRICS.items():
            vals = [x for x in (_num(r.get(k)) for r in rs if r.get("instance_id", "") != "") if x is not None]
            t[k] = (float(np.sum(vals)) if how == "sum" else float(np.mean(vals))) if vals else None
        out.append(t)
    return out, left


def describe(values: Sequence[float]) -> dict:
    v = np.asarray(values, dtype=np.float64)
    if not len(v):
        return {"n": 0, "mean": None, "sd": None, "median": None, "min": None, "max": None}
    return {"n": int(len(v)), "mean": float(v.mean()), "sd": float(v.std(ddof=1)) if len(v) > 1 else None,
            "median": float(np.median(v)), "min": float(v.min()), "max": float(v.max())}


def _pingouin():
    with warnings.catch_warnings():  # pingouin's import-time notices (pandas/outdated checks) are not ours
        warnings.simplefilter("ignore")
        import pingouin
    return pingouin


def _rec(df) -> dict:
    r = df.to_dict("records")[0]
    return {str(k).replace("-", "_").replace("%", ""): v for k, v in r.items()}


def between_conditions(groups: dict[str, list[float]]) -> dict:
    """The test between the conditions with at least two values: {"test", "p", "effect" (name, value), "ci95"
    (of the difference, two conditions), "statistic", "dof", "note"}; test None with a note when none can run."""
    ok = {g: v for g, v in groups.items() if len(v) >= 2}
    few = [g for g, v in groups.items() if 0 < len(v) < 2]
    note = "; ".join(f"{g}: one trial, described but not tested (a single value has no spread)" for g in few)
    empty = {"test": None, "p": None, "effect": None, "effect_size": None, "ci95": None, "statistic": None,
             "dof": None}
    if len(ok) < 2:
        why = "fewer than two conditions with two or more trials" if groups else "no values"
        return {**empty, "note": "; ".join(x for x in (note, f"no test: {why}") if x)}
    if all(np.ptp(v) == 0 for v in ok.values()):
        same = len({v[0] for v in ok.values()}) == 1
        return {**empty, "note": "; ".join(x for x in (note, "no test: every trial has the same value" if same else
                                                  "no test: no spread within any condition") if x)}
    pg = _pingouin()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # a zero-spread condition beside a spread one: pingouin's own
        if len(ok) == 2:
            (ga, a), (gb, b) = ok.items()
            r = _rec(pg.ttest(np.asarray(a, float), np.asarray(b, float), correction=True))
            ci = r.get("CI95")
            return {"test": f"Welch t-test ({ga} vs {gb})", "statistic": float(r["T"]), "dof": float(r["dof"]),
                    "p": float(r["p_val"]), "effect": "Cohen's d",
                    "effect_size": float(r["cohen_d"]),
                    "ci95": None if ci is None else [float(ci[0]), float(ci[1])],
                    "difference": float(np.mean(a) - np.mean(b)), "note": note}
        import pandas as pd

        df = pd.DataFrame([{"g": g, "v": x} for g, v in ok.items() for x in v])
        r = _rec(pg.welch_anova(data=df, dv="v", between="g"))
        return {"test": "Welch ANOVA", "statistic": float(r["F"]), "dof": [float(r["ddof1"]), float(r["ddof2"])],
                "p": float(r.get("p_unc", np.nan)), "effect": "partial eta squared", "effect_size": float(r["np2"]),
                "ci95": None, "note": note}


def compare(trials: Sequence[dict], by: str, metrics: Optional[Sequence[str]] = None) -> list[dict]:
    """Per metric: {"metric", "label", "conditions": {condition: describe(...) + "values": [(trial, value)]},
    "test": between_conditions(...)}; a metric no trial measured is left out."""
    known = list(INSTANCE_METRICS) + list(TRIAL_METRICS)
    unknown = [m for m in metrics or () if m not in known]
    if unknown:
        raise ConfigError(f"--metric {', '.join(unknown)}: not a metric a study compares; known: {', '.join(known)}")
    metrics = list(metrics) if metrics else known
    conds = list(dict.fromkeys(t[by] for t in trials))
    out = []
    for m in metrics:
        per = {c: [(t["trial"], t[m]) for t in trials if t[by] == c and t.get(m) is not None] for c in conds}
        if not any(per.values()):
            continue
        groups = {c: [v for _, v in vals] for c, vals in per.items() if vals}
        out.append({"metric": m, "label": METRIC_LABELS.get(m, m.replace("_", " ")),
                    "conditions": {c: {**describe([v for _, v in per[c]]), "values": per[c]} for c in conds},
                    "test": between_conditions(groups)})
    return out


def load_results(results_dir: Union[str, Path]) -> list[dict]:
    """trials.csv of a `hpt4m batch` folder, as dicts."""
    p = Path(results_dir) / "trials.csv"
    if not p.is_file():
        raise RunFolderError(f"{results_dir}: no trials.csv; give the --out folder of `hpt4m batch`")
    with open(p, newline="") as fh:
        return list(csv.DictReader(fh))


def scanpath_similarity(results_dir: Union[str, Path], trials: Sequence[dict], by: str) -> list[dict]:
    """MultiMatch similarity (hpt4m.metrics.scanpath.multimatch) of every pair of trials' scanpaths (person 1 of
    each RESULTS_DIR/TRIAL/trial.json), averaged per pair of conditions: [{"a", "b", "pairs", dimension: mean}];
    pairs where a path is too short (under 3 visits) are not counted."""
    import itertools
    import json

    from .scanpath import MULTIMATCH_DIMENSIONS, multimatch

    paths = {}
    for t in trials:
        try:
            sp = json.loads((Path(results_dir) / t["trial"] / "trial.json").read_text()).get("scanpath") or {}
        except (OSError, ValueError):
            continue
        person = next(iter(sp.get("people", {}).values()), None)
        if person is not None:
            paths[t["trial"]] = (t[by], person["visits"])
    sums: dict[tuple[str, str], list[dict]] = {}
    for (na, (ca, va)), (nb, (cb, vb)) in itertools.combinations(paths.items(), 2):
        sim = multimatch(va, vb)
        if sim is not None:
            sums.setdefault(tuple(sorted((ca, cb))), []).append(sim)
    return [{"a": a, "b": b, "pairs": len(v), **{d: float(np.mean([s[d] for s in v])) for d in MULTIMATCH_DIMENSIONS}}
            for (a, b), v in sorted(sums.items())]
