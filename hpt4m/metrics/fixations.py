"""Fixation events of the head's gaze through pymovements: I-VT on the head direction's angular velocity.

`pymovements.events.ivt` finds the fixations: runs of samples whose angular velocity is below
`velocity_threshold_deg_s`, lasting at least `minimum_duration_s`; frames without a pose are NaN and split them.
The velocity (`FixationParams.velocity`):
- "window" (the default): the gaze direction's turn across `window_s` over its time (hpt4m.metrics.attention.
  head_speed, the measure the attention metrics' I-VT uses, validated against the simulator's truth);
- "savitzky-golay": pymovements' own, `pymovements.transforms.numpy.pos2vel` (a Savitzky-Golay derivative over
  `window_s`, order 2) of the head direction as a 2D gaze position in degrees (x = unwrapped yaw * cos(pitch), so
  that x degrees are degrees of arc, y = pitch). Measured against truth it fits a head less well
  (docs/attention-science.md, "Fixations through pymovements"), so it is an option, not the default.
The thresholds are the head's, not the eye's (hpt4m.metrics.attention's docstring: a still head wobbles at 1-3
deg/s, a turn between neighbours 20 cm apart peaks under 20 deg/s), so the default is 5 deg/s over 0.5 s.

pymovements pulls polars; it is imported in the functions that use it.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Optional

import numpy as np
from numpy.typing import NDArray

from .trial import Trial


@dataclass(frozen=True)
class FixationParams:
    """I-VT on the head direction."""

    velocity_threshold_deg_s: float = 5.0  # a fixation while the head turns slower than this
    window_s: float = 0.5  # s, the Savitzky-Golay window of the velocity (odd number of frames, at least 5)
    minimum_duration_s: float = 0.1  # s, shorter fixations are dropped (pymovements' minimum_duration)
    velocity: str = "window"  # "window" (attention.head_speed) or "savitzky-golay" (pymovements' pos2vel)


def _pymovements():
    with warnings.catch_warnings():  # polars/pymovements import-time deprecation notices are theirs, not ours
        warnings.simplefilter("ignore")
        import pymovements.events as events
        from pymovements.transforms import numpy as pm_numpy
    return events, pm_numpy


def head_positions_deg(trial: Trial) -> NDArray[np.float64]:
    """(F, 2) degrees: unwrapped yaw * cos(pitch), pitch; NaN without a pose."""
    yaw = np.asarray(trial.yaw_deg, dtype=np.float64).copy()
    ok = np.isfinite(yaw)
    if ok.any():
        yaw[ok] = np.degrees(np.unwrap(np.radians(yaw[ok])))  # a turn across +-180 deg is not a 360 deg jump
    pitch = np.asarray(trial.pitch_deg, dtype=np.float64)
    return np.stack([yaw * np.cos(np.radians(pitch)), pitch], axis=1)


def head_velocity(trial: Trial, params: FixationParams = FixationParams()) -> NDArray[np.float64]:
    """(F, 2) deg/s, pymovements' Savitzky-Golay velocity of head_positions_deg (NaN near frames without a pose)."""
    _, pm_numpy = _pymovements()
    pos = head_positions_deg(trial)
    fps = 1.0 / trial.period if trial.period > 0 else 0.0
    n = int(round(params.window_s * fps)) | 1  # odd
    n = max(n, 5)
    if len(pos) < n or fps <= 0:
        return np.full_like(pos, np.nan)
    return pm_numpy.pos2vel(pos, sampling_rate=fps, method="savitzky_golay", window_length=n, polyorder=2,
                            mode="nearest")  # "interp" (the default) fits the ends by least squares, which refuses NaN


def detect_fixations(trial: Trial, params: FixationParams = FixationParams()) -> list[tuple[int, int]]:
    """[(first frame, last frame)] (indices into the trial's frames, inclusive) of pymovements' I-VT fixations."""
    from .attention import head_speed

    events, _ = _pymovements()
    if params.velocity == "window":  # ivt takes (N, 2) velocities and thresholds their norm: the speed and 0
        speed = np.where(np.isfinite(trial.yaw_deg), head_speed(trial, params.window_s), np.nan)  # no pose: no fixation
        vel = np.stack([speed, np.zeros_like(speed)], axis=1) if len(trial.t) else np.zeros((0, 2))
    elif params.velocity == "savitzky-golay":
        vel = head_velocity(trial, params)
    else:
        raise ValueError(f"FixationParams.velocity {params.velocity!r}: expected 'window' or 'savitzky-golay'")
    if len(vel) == 0 or not np.isfinite(vel).any():
        return []
    steps = np.arange(len(vel), dtype=np.int64)
    min_frames = max(int(round(params.minimum_duration_s / trial.period)), 1) if trial.period > 0 else 1
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # pymovements warns about NaN samples, which we pass on purpose
        ev = events.ivt(vel, timesteps=steps, minimum_duration=min_frames,
                        velocity_threshold=params.velocity_threshold_deg_s)
    df = ev.frame
    return [(int(a), int(b)) for a, b in zip(df["onset"].to_list(), df["offset"].to_list())]


def fixation_mask(trial: Trial, params: FixationParams = FixationParams(),
                  fixations: Optional[list[tuple[int, int]]] = None) -> NDArray[np.bool_]:
    """(F,) True on the frames inside a fixation."""
    fixations = detect_fixations(trial, params) if fixations is None else fixations
    out = np.zeros(len(trial.t), dtype=bool)
    for a, b in fixations:
        out[a:b + 1] = True
    return out


# Pupil Cloud's aoi_metrics.csv columns, in its order (docs.pupil-labs.com, Pupil Cloud > Visualizations > Areas of
# Interest > Export Format: github.com/pupil-labs/pupil-docs, neon/pupil-cloud/visualizations/areas-of-interest/index.md)
PUPIL_AOI_METRICS_COLUMNS = ("label id", "recording id", "recording name", "aoi label", "average fixation duration [ms]",
                             "total fixations", "time to first fixation [ms]", "total fixation duration [ms]")


def aoi_fixations(trial: Trial, metric_params=None, params: FixationParams = FixationParams()) -> list[dict]:
    """Each I-VT fixation with the instance its gaze line hits on most of its frames (hpt4m.metrics.attention's
    AOI hit without its own stillness test: the fixation is the stillness), or None: dicts with start_s, end_s
    (s from the trial's start, end = last frame + one period), duration_s, instance id (or None)."""
    import dataclasses

    from .attention import MetricParams, gaze_hits

    p = metric_params or MetricParams.of(trial)
    hits = gaze_hits(trial, dataclasses.replace(p, fixation_below_deg_s=float("inf")))  # geometry only; NaN: no hit
    out = []
    for a, b in detect_fixations(trial, params):
        ids = hits[a:b + 1]
        ids = ids[ids >= 0]
        best = None
        if len(ids):
            vals, counts = np.unique(ids, return_counts=True)
            if counts.max() * 2 > b - a + 1:  # most of the fixation's frames
                best = int(vals[np.argmax(counts)])
        out.append({"start_s": round(float(trial.t[a] - trial.t0), 3), "end_s": round(float(trial.t[b] - trial.t0 + trial.period), 3),
                    "duration_s": round(float(trial.t[b] - trial.t[a] + trial.period), 3), "instance": best})
    return out


def pupil_aoi_metrics(trial: Trial, recording_id: str, recording_name: str, metric_params=None,
                      params: FixationParams = FixationParams(), fixations: Optional[list[dict]] = None) -> list[dict]:
    """The rows of aoi_metrics.csv (PUPIL_AOI_METRICS_COLUMNS), one per instance: label id = the instance id, aoi
    label = its name (CLASS #N). An instance never fixated has 0 fixations and empty duration/time cells; a trial
    with no fixation at all has every metric cell empty (nothing was measured, which is not zero)."""
    from ..ooi.events import instance_name

    fix = aoi_fixations(trial, metric_params, params) if fixations is None else fixations
    rows = []
    for inst in trial.meta.get("instances", []):
        iid = int(inst["id"])
        mine = [f for f in fix if f["instance"] == iid]
        total = sum(f["duration_s"] for f in mine)
        row = {"label id": iid, "recording id": recording_id, "recording name": recording_name,
               "aoi label": instance_name(inst["cls"], int(inst.get("number") or iid)),
               "average fixation duration [ms]": round(1000 * total / len(mine), 1) if mine else None,
               "total fixations": len(mine) if fix else None,
               "time to first fixation [ms]": round(1000 * mine[0]["start_s"], 1) if mine else None,
               "total fixation duration [ms]": round(1000 * total, 1) if mine else (0.0 if fix else None)}
        rows.append(row)
    return rows
