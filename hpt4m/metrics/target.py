"""3D attention-target accuracy (GFIE-style): the point said to be attended against the truly fixated one.

Per frame, the 3D distance in metres between the predicted and the true target, and the angular error in degrees
between the two directions from the true eye (the head centre) to them; summarised by median, p90 and the share
within 0.10 m. Frames are those of a fixation as `hpt4m.metrics.attention` defines it for the gaze hits (the head's
gaze turning slower than fixation_below_deg_s over speed_window_s).

The anchor a reader will compare with: image-based RGB-D gaze-target estimation (Hu et al., "Gaze target estimation
inspired by interactive attention", IEEE TIM 2022, on GFIE) reaches 0.307 m and 19.8 deg -- from a single image, a
different input from ours (a tracked head pose and a depth map over time).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np
from numpy.typing import NDArray

from .attention import MetricParams, head_speed

WITHIN_M = 0.10  # the share of frames within this distance is reported
ANCHOR = {"distance_m": 0.307, "angle_deg": 19.8, "source": "Hu et al., IEEE TIM 2022, on GFIE, from single RGB-D images"}


@dataclass
class GazeTrace:
    """The part of a trial that the fixation filter reads (hpt4m.metrics.attention.head_speed): times and gaze."""

    t: NDArray[np.float64]  # (F,) s
    gaze_dir: NDArray[np.float64]  # (F, 3) unit gaze directions, world; NaN rows: no pose

    @property
    def period(self) -> float:
        return float(np.median(np.diff(self.t))) if len(self.t) > 1 else 0.0


def fixation_mask(t: NDArray, gaze_dir: NDArray, params: Optional[MetricParams] = None) -> NDArray[np.bool_]:
    """(F,) True on the frames of a fixation: the existing filter of the gaze hits (attention.head_speed, the gaze's
    turn across params.speed_window_s, below params.fixation_below_deg_s); frames without a pose are not."""
    p = params or MetricParams()
    tr = GazeTrace(np.asarray(t, dtype=np.float64), np.asarray(gaze_dir, dtype=np.float64))
    if len(tr.t) == 0:
        return np.zeros(0, dtype=bool)
    s = head_speed(tr, p.speed_window_s)  # duck-typed: head_speed reads t, period and gaze_dir only
    with np.errstate(invalid="ignore"):
        return np.asarray(s < p.fixation_below_deg_s, dtype=bool)


def target_errors(pred: NDArray, true: NDArray, eye: NDArray) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """((N,) metres between pred (N, 3) and true (N, 3) points, (N,) degrees between the directions from eye (N, 3)
    to each). All in one frame (world). NaN rows give NaN."""
    pred, true, eye = (np.asarray(a, dtype=np.float64).reshape(-1, 3) for a in (pred, true, eye))
    dist = np.linalg.norm(pred - true, axis=1)
    a, b = pred - eye, true - eye
    with np.errstate(invalid="ignore", divide="ignore"):
        cos = np.einsum("ij,ij->i", a, b) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
        ang = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
    return dist, ang


def summarize_errors(dist: NDArray, angle: NDArray, *, frames: Optional[int] = None, within_m: float = WITHIN_M) -> dict:
    """median and p90 of the distance (m) and the angle (deg), and the share within `within_m`, over the finite
    entries; `frames` (the fixation frames asked for, default len(dist)) gives `coverage`, the share that had a
    prediction. No entries: every figure is None (empty, not zero)."""
    d = np.asarray(dist, dtype=np.float64)
    a = np.asarray(angle, dtype=np.float64)
    ok = np.isfinite(d) & np.isfinite(a)
    n_all = len(d) if frames is None else int(frames)
    out = {"frames": n_all, "n": int(ok.sum()), "coverage": round(float(ok.sum()) / n_all, 4) if n_all else None,
           "within_m": within_m}
    if not ok.any():
        return {**out, "median_m": None, "p90_m": None, "within_share": None, "median_deg": None, "p90_deg": None}
    d, a = d[ok], a[ok]
    return {**out, "median_m": round(float(np.median(d)), 4), "p90_m": round(float(np.percentile(d, 90)), 4),
            "within_share": round(float(np.mean(d <= within_m)), 4), "median_deg": round(float(np.median(a)), 3),
            "p90_deg": round(float(np.percentile(a, 90)), 3)}
