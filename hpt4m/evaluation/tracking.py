"""Head-pose tracking metrics against ground truth: yaw, full rotation and position errors.

Yaw is the heading of the head's +x axis (the gaze) about the world's up axis (z), with both the
tracked and the true head rotation expressed in the simulator world through truth.T_world_camera.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterable, Optional

import numpy as np
from numpy.typing import NDArray

from ..geometry import rotation_angle


def world_yaw(T_world_camera: NDArray, T_camera_head: NDArray) -> float:
    """Heading (radians, about world z, 0 = world +x) of the head's +x axis."""
    x = np.asarray(T_world_camera)[:3, :3] @ np.asarray(T_camera_head)[:3, 0]
    return float(np.arctan2(x[1], x[0]))


def wrap_angle(a: NDArray | float) -> NDArray | float:
    """Angle(s) wrapped to [-pi, pi)."""
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


@dataclass
class TrackingRecord:
    """One frame of a tracking run: the truth, what the tracker said, and how long it took."""

    timestamp: float  # seconds
    T_world_camera: NDArray[np.float64]  # (4, 4)
    T_true: NDArray[np.float64]  # (4, 4) true T_camera_head
    T_tracked: Optional[NDArray[np.float64]]  # (4, 4) tracked T_camera_head, None when no pose
    ms: float  # tracker time for this frame, milliseconds
    support: int = 0  # features the tracker's fit used (HeadPose.support)
    reason: str = ""
    helmet_visible: bool = True


@dataclass
class TrackingErrors:
    """Per-frame error arrays of a run (NaN where the tracker gave no pose)."""

    t: NDArray[np.float64]  # (N,) seconds
    yaw_true_deg: NDArray[np.float64]  # (N,)
    yaw_tracked_deg: NDArray[np.float64]  # (N,) NaN when untracked
    yaw_error_deg: NDArray[np.float64]  # (N,) signed, wrapped; NaN when untracked
    angular_error_deg: NDArray[np.float64]  # (N,) full rotation error; NaN when untracked
    position_error_mm: NDArray[np.float64]  # (N,) NaN when untracked
    ms: NDArray[np.float64]  # (N,)
    reasons: list[str] = field(default_factory=list)
    helmet_visible: Optional[NDArray[np.bool_]] = None  # (N,) the simulator saw the helmet in the image


def frame_errors(records: Iterable[TrackingRecord]) -> TrackingErrors:
    """Errors of every record."""
    recs = list(records)
    n = len(recs)
    t, yt, yk, ye, ae, pe, ms = (np.full(n, np.nan) for _ in range(7))
    for i, r in enumerate(recs):
        t[i] = r.timestamp
        ms[i] = r.ms
        yt[i] = np.degrees(world_yaw(r.T_world_camera, r.T_true))
        if r.T_tracked is None:
            continue
        yk[i] = np.degrees(world_yaw(r.T_world_camera, r.T_tracked))
        ye[i] = np.degrees(wrap_angle(np.radians(yk[i] - yt[i])))
        ae[i] = np.degrees(rotation_angle(r.T_tracked[:3, :3], r.T_true[:3, :3]))
        pe[i] = 1e3 * float(np.linalg.norm(r.T_tracked[:3, 3] - r.T_true[:3, 3]))
    return TrackingErrors(t, yt, yk, ye, ae, pe, ms, [r.reason for r in recs], np.array([r.helmet_visible for r in recs], dtype=bool))


def _stats(x: NDArray, *, keys=("mean", "std", "p95")) -> dict:
    x = x[np.isfinite(x)]
    if not len(x):
        return {k: None for k in keys}
    out = {"mean": float(np.mean(x)), "std": float(np.std(x)), "p95": float(np.percentile(x, 95)),
           "median": float(np.median(x)), "max": float(np.max(x))}
    return {k: round(out[k], 4) for k in keys}


def summarize(err: TrackingErrors, *, good_deg: float = 5.0) -> dict:
    """The metrics of `hpt4m eval tracking` (plain data, JSON-safe).

    yaw_error_deg is of the absolute yaw error; front_back_flips counts frames whose full rotation
    error is over 90°; tracked_within_5deg_fraction counts frames with a pose within good_deg;
    tracked_fraction_of_visible counts only the frames where the helmet is in the image at all.
    """
    n = len(err.t)
    tracked = np.isfinite(err.angular_error_deg)
    vis = err.helmet_visible if err.helmet_visible is not None else np.ones(n, dtype=bool)
    reasons: dict[str, int] = {}
    for r, ok in zip(err.reasons, tracked):
        if not ok:
            key = r.split(" (")[0] if r else "?"
            reasons[key] = reasons.get(key, 0) + 1
    return {
        "frames": int(n),
        "tracked_fraction": round(float(tracked.mean()) if n else 0.0, 4),
        "helmet_visible_frames": int(vis.sum()),
        "tracked_fraction_of_visible": round(float(tracked[vis].mean()) if vis.any() else 0.0, 4),
        "tracked_within_5deg_fraction": round(float((tracked & (np.nan_to_num(err.angular_error_deg, nan=1e9) <= good_deg)).mean()) if n else 0.0, 4),
        "yaw_error_deg": _stats(np.abs(err.yaw_error_deg)),
        "yaw_signed_error_deg": _stats(err.yaw_error_deg, keys=("mean", "std")),
        "angular_error_deg": _stats(err.angular_error_deg),
        "position_error_mm": _stats(err.position_error_mm, keys=("mean", "p95")),
        "front_back_flips": int(np.sum(np.nan_to_num(err.angular_error_deg, nan=0.0) > 90.0)),
        "ms_per_frame": _stats(err.ms, keys=("median", "p95")),
        "untracked_reasons": dict(sorted(reasons.items(), key=lambda kv: -kv[1])),
    }


def run_tracker(source, tracker, *, frames: Optional[int] = None) -> list[TrackingRecord]:
    """Run `tracker` over the frames of a ground-truth `source`; one record per frame."""
    import time

    from ..errors import SourceError

    if not getattr(source, "has_truth", False):
        raise SourceError(f"{source.uri}: has no ground truth; tracking evaluation needs a synthetic source")
    tracker.reset()
    recs: list[TrackingRecord] = []
    for frame in source:
        if frames is not None and len(recs) >= frames:
            break
        t0 = time.perf_counter()
        res = tracker.update(frame)
        ms = (time.perf_counter() - t0) * 1e3
        truth = frame.truth
        recs.append(TrackingRecord(
            timestamp=frame.timestamp, T_world_camera=np.asarray(truth.T_world_camera, dtype=np.float64),
            T_true=np.asarray(truth.T_camera_head, dtype=np.float64),
            T_tracked=None if res.pose is None else res.pose.T_camera_head.copy(), ms=ms,
            support=res.pose.support if res.pose is not None else 0, reason=res.reason,
            helmet_visible=bool(truth.helmet_visible),
        ))
    return recs


def plot_yaw(err: TrackingErrors, path: str, *, title: str = "") -> None:
    """Tracked vs true yaw over time (as the thesis's Figure 23), and the error below, as a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    unwrap = lambda y: np.degrees(np.unwrap(np.radians(y)))  # noqa: E731
    yt = unwrap(err.yaw_true_deg)
    # tracked yaw drawn on the same branch as the truth
    yk = yt + err.yaw_error_deg
    fig, (a0, a1) = plt.subplots(2, 1, figsize=(10, 5.5), sharex=True, gridspec_kw={"height_ratios": [3, 1.4]})
    a0.plot(err.t, yt, color="tab:blue", lw=1.5, label="true head yaw")
    a0.plot(err.t, yk, color="tab:orange", lw=1.0, label="HPT4M tracked yaw")
    a0.set_ylabel("yaw (deg, world)")
    a0.legend(loc="upper right")
    a0.grid(alpha=0.3)
    if title:
        a0.set_title(title)
    a1.plot(err.t, err.yaw_error_deg, color="tab:red", lw=0.8, label="yaw error")
    a1.plot(err.t, err.angular_error_deg, color="tab:gray", lw=0.8, alpha=0.7, label="rotation error")
    a1.axhline(0, color="k", lw=0.5)
    a1.set_ylabel("error (deg)")
    a1.set_xlabel("time (s)")
    a1.legend(loc="upper right")
    a1.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
