"""Scanpaths: the ordered visits to the areas of interest, their transitions, entropies, revisits and MultiMatch.

A person's scanpath is the list of their visits (hpt4m.metrics.attention.visits: runs of gaze hits on one
instance) ordered by start time. From the sequence of visited AOIs:

- the transition matrix: counts[i, j] = how often a visit to AOI i is followed by a visit to AOI j, and its
  row-normalised probabilities p_ij = counts[i, j] / sum_j counts[i, j] (a row with no transition out of it,
  the AOI the path ended on, has no probabilities: NaN, null in JSON). Consecutive visits to one AOI (the gaze
  left to no AOI and came back) are a self-transition i -> i;
- gaze transition entropy after Krejtz et al. (2015), "Gaze transition entropy", ACM TAP 13(1):4:
      stationary entropy  H_s = - sum_i pi_i log2 pi_i
      transition entropy  H_t = - sum_i pi_i sum_j p_ij log2 p_ij
  with pi the stationary distribution, estimated as Krejtz et al. do from the share of visits on each AOI
  (pi_i = visits to i / all visits), and 0 log 0 = 0. Both are in bits; the normalised ones divide by
  log2(number of AOIs visited) (1 = spread evenly / fully random, 0 = one AOI / fully predictable); with one
  AOI visited they are 0 and the normalised ones undefined;
- revisits: visits to an AOI after its first (per AOI, and in all);
- MultiMatch similarity between two scanpaths (Jarodzka et al. 2010, Dewhurst et al. 2012) through
  `multimatch_gaze.docomparison`: five dimensions (vector, direction, length, position, duration) in [0, 1].
  Each visit is a "fixation" at the gaze's mean yaw/pitch over the visit, in degrees on a 360 x 180 "screen"
  (yaw relative to the two paths' common mean heading, so a path across +-180 deg does not jump).

People: one person per trial today, keyed "1" (`PERSON`); a trial with several participants keys each
person's scanpath by their id. These are hand-written: no maintained Python library computes AOI transition
matrices and Krejtz entropies from a visit list (pymovements' events stop at fixations; a dozen lines of
numpy are easier to check by hand than a dependency).
"""

from __future__ import annotations

import math
from typing import Optional, Sequence

import numpy as np
from numpy.typing import NDArray

from .attention import MetricParams, instance_metrics
from .trial import Trial

PERSON = "1"  # the one participant of a trial until traces carry several
MULTIMATCH_DIMENSIONS = ("vector", "direction", "length", "position", "duration")
SCREEN_DEG = (360.0, 180.0)  # MultiMatch's "screen": yaw x pitch, degrees


def ordered_visits(intervals: dict[str, Sequence[tuple[float, float]]]) -> list[tuple[str, float, float]]:
    """[(aoi, start s, end s)] of every AOI's visits, in the order they started (ties: by AOI name)."""
    out = [(name, float(a), float(b)) for name, vis in intervals.items() for a, b in vis]
    return sorted(out, key=lambda v: (v[1], v[0]))


def transition_counts(sequence: Sequence[str], labels: Optional[Sequence[str]] = None) -> tuple[list[str], NDArray[np.int64]]:
    """(labels, counts (L, L) int): counts[i, j] = times `sequence` goes from labels[i] to labels[j] in one step.
    labels default to the AOIs in order of their first visit."""
    labels = list(dict.fromkeys(sequence)) if labels is None else list(labels)
    index = {a: k for k, a in enumerate(labels)}
    counts = np.zeros((len(labels), len(labels)), dtype=np.int64)
    for a, b in zip(sequence[:-1], sequence[1:]):
        counts[index[a], index[b]] += 1
    return labels, counts


def transition_probabilities(counts: NDArray) -> NDArray[np.float64]:
    """(L, L) row-normalised counts; a row without transitions is NaN (the probabilities are undefined)."""
    c = np.asarray(counts, dtype=np.float64)
    rows = c.sum(axis=1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(rows > 0, c / rows, np.nan)


def _plogp(p: NDArray) -> NDArray:
    p = np.asarray(p, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(p > 0, p * np.log2(np.where(p > 0, p, 1.0)), 0.0)


def gaze_entropies(sequence: Sequence[str], labels: Optional[Sequence[str]] = None) -> dict:
    """Krejtz et al. (2015) stationary and transition entropy of an AOI sequence (module docstring), in bits and
    normalised by log2(AOIs visited); every value None for an empty sequence."""
    keys = ("stationary_entropy_bits", "transition_entropy_bits", "stationary_entropy_norm", "transition_entropy_norm")
    if not len(sequence):
        return dict.fromkeys(keys)
    labels, counts = transition_counts(sequence, labels)
    visits = np.array([sum(1 for s in sequence if s == a) for a in labels], dtype=np.float64)
    pi = visits / visits.sum()
    p = np.nan_to_num(transition_probabilities(counts), nan=0.0)  # no row: no term
    hs = float(-_plogp(pi).sum()) + 0.0  # + 0.0: no "-0.0" when every term is 0
    ht = float(-(pi * _plogp(p).sum(axis=1)).sum()) + 0.0
    n = int((visits > 0).sum())
    hmax = math.log2(n) if n > 1 else None
    return {"stationary_entropy_bits": round(hs, 6), "transition_entropy_bits": round(ht, 6),
            "stationary_entropy_norm": None if hmax is None else round(hs / hmax, 6),
            "transition_entropy_norm": None if hmax is None else round(ht / hmax, 6)}


def revisits(sequence: Sequence[str]) -> dict[str, int]:
    """Per AOI, its visits after the first (an AOI visited once has 0)."""
    out: dict[str, int] = {}
    for a in sequence:
        out[a] = out.get(a, -1) + 1
    return out


def multimatch(path_a: Sequence[dict], path_b: Sequence[dict]) -> Optional[dict]:
    """MultiMatch similarity of two scanpaths (lists of visits with yaw_deg, pitch_deg, duration_s), as
    {dimension: value in [0, 1]}; None when either path has fewer than 3 visits (MultiMatch needs two saccades)
    or a visit without a gaze direction."""
    import multimatch_gaze

    if len(path_a) < 3 or len(path_b) < 3:
        return None
    visits = list(path_a) + list(path_b)
    if any(v.get("yaw_deg") is None or v.get("pitch_deg") is None for v in visits):
        return None
    yaw = np.radians([v["yaw_deg"] for v in visits])
    centre = math.degrees(math.atan2(float(np.sin(yaw).sum()), float(np.cos(yaw).sum())))

    def vectors(path):
        rel = [((v["yaw_deg"] - centre + 180.0) % 360.0, v["pitch_deg"] + 90.0, v["duration_s"]) for v in path]
        return np.rec.fromrecords(rel, names=("start_x", "start_y", "duration"))

    sim = multimatch_gaze.docomparison(vectors(path_a), vectors(path_b), screensize=list(SCREEN_DEG))
    return {k: round(float(x), 6) for k, x in zip(MULTIMATCH_DIMENSIONS, np.ravel(sim))}


def _direction(trial: Trial, start: float, end: float) -> tuple[Optional[float], Optional[float]]:
    """The mean gaze direction (yaw, pitch deg) over the frames of [start, end) s (trial time from t0)."""
    t = trial.t - trial.t0
    half = 0.5 * trial.period  # the visit times are rounded to ms: a frame is in when its time is within half a frame
    sel = (t >= start - half) & (t < end - half)
    g = trial.gaze_dir[sel]
    g = g[np.isfinite(g).all(axis=1)]
    if not len(g):
        return None, None
    m = g.mean(axis=0)
    yaw = math.degrees(math.atan2(m[1], m[0]))
    pitch = math.degrees(math.atan2(-m[2], math.hypot(m[0], m[1])))
    return round(yaw, 3), round(pitch, 3)


def path_summary(visits: list[dict]) -> dict:
    """The figures of one ordered visit list (each visit a dict with aoi, start_s, end_s, duration_s)."""
    seq = [v["aoi"] for v in visits]
    labels, counts = transition_counts(seq)
    probs = transition_probabilities(counts)
    rev = revisits(seq)
    return {"visits": visits, "sequence": seq, "aois": labels,
            "transition_counts": counts.tolist(),
            "transition_probabilities": [[None if not np.isfinite(x) else round(float(x), 6) for x in row] for row in probs],
            "transitions": int(counts.sum()), **gaze_entropies(seq, labels), "revisits": rev,
            "total_revisits": sum(rev.values()) if visits else None,
            "mean_visit_s": round(float(np.mean([v["duration_s"] for v in visits])), 3) if visits else None}


def person_scanpath(trial: Trial, params: Optional[MetricParams] = None, *, rows: Optional[list[dict]] = None) -> dict:
    """One person's scanpath over the trial's instances (the AOIs): path_summary of the ordered visits, each
    visit with the AOI's name and id, start / end / duration (s from the trial's start) and mean gaze direction."""
    p = params or MetricParams.of(trial)
    rows = instance_metrics(trial, p) if rows is None else rows
    by_name = {r["name"]: r for r in rows}
    ordered = ordered_visits({r["name"]: r["visit_intervals"] for r in rows})
    visits = []
    for name, a, b in ordered:
        yaw, pitch = _direction(trial, a, b)
        visits.append({"aoi": name, "id": by_name[name]["id"], "start_s": round(a, 3), "end_s": round(b, 3),
                       "duration_s": round(b - a, 3), "yaw_deg": yaw, "pitch_deg": pitch})
    return path_summary(visits)


def truth_path(trial: Trial, params: Optional[MetricParams] = None) -> Optional[dict]:
    """The simulator's true scanpath (visits of truth_looking_at, cut as the instances' are); None without truth."""
    from .attention import visits as cut

    if not trial.has_truth:
        return None
    p = params or MetricParams.of(trial)
    looking = np.array(trial.truth_looking_at, dtype=object)
    intervals = {o["name"]: [(a - trial.t0, b - trial.t0) for a, b in cut(trial.t, looking == o["name"], trial.period,
                                                                        gap=p.gap, min_visit=p.min_visit)]
                 for o in trial.meta["truth_objects"]}
    visits = []
    for name, a, b in ordered_visits(intervals):
        yaw, pitch = _direction(trial, a, b)
        visits.append({"aoi": name, "start_s": round(a, 3), "end_s": round(b, 3), "duration_s": round(b - a, 3),
                       "yaw_deg": yaw, "pitch_deg": pitch})
    return path_summary(visits)


def visit_order_check(path: dict, truth: dict, instance_to_truth: dict[str, str]) -> dict:
    """The tracked visit order against the true one: the instance sequence renamed to the truth objects they
    match (unmatched: "?"), and whether it equals the true sequence exactly."""
    seq = [instance_to_truth.get(a, "?") for a in path["sequence"]]
    true = truth["sequence"]
    first = next((k for k, (a, b) in enumerate(zip(seq, true)) if a != b), None)
    if first is None and len(seq) != len(true):
        first = min(len(seq), len(true))
    return {"sequence_as_truth": seq, "truth_sequence": true, "exact": seq == true, "first_difference": first}


def trial_scanpaths(trial: Trial, params: Optional[MetricParams] = None, *, rows: Optional[list[dict]] = None,
                    check: Optional[dict] = None) -> dict:
    """What trial.json's "scanpath" holds: {"people": {PERSON: person_scanpath}, "fixation_frames": frames whose
    head was still enough for a fixation, "note"} and, on simulated trials, "truth" (the true path) and
    "order" (visit_order_check against it). `rows`/`check`: instance_metrics / truth_check already computed."""
    from .attention import head_speed
    from .truth import truth_check

    p = params or MetricParams.of(trial)
    rows = instance_metrics(trial, p) if rows is None else rows
    still = int(np.sum(head_speed(trial, p.speed_window_s) < p.fixation_below_deg_s)) if len(trial.t) else 0
    path = person_scanpath(trial, p, rows=rows)
    out = {"people": {PERSON: path}, "fixation_frames": still, "params": p.to_dict(), "note": ""}
    if not path["visits"]:
        out["note"] = ("no fixations: the head was never still enough (below "
                       f"{p.fixation_below_deg_s:g} deg/s) for a fixation" if still == 0 else
                       "no fixation landed on an instance (area of interest)")
    truth = truth_path(trial, p)
    if truth is not None:
        check = truth_check(trial, p) if check is None else check
        to_truth = {o["instance"]["name"]: o["name"] for o in check.get("objects", []) if o.get("instance")}
        out["truth"] = truth
        out["order"] = visit_order_check(path, truth, to_truth)
        out["multimatch_vs_truth"] = multimatch(path["visits"], truth["visits"])
    return out
