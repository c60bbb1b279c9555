"""A processed trial as the metrics and the report read it: the run folder's files, checked and loaded."""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional, Union

import numpy as np
from numpy.typing import NDArray

from ..errors import RunFolderError
from ..export.trace import TRACE_COLUMNS, TRACE_FILE, TRACE_FORMAT, TRIAL_FILE

# what a report needs: name -> what writes it
REQUIRED_FILES = {TRACE_FILE: "the attention trace", TRIAL_FILE: "the trial's metadata",
                  "summary.json": "the run summary", "config.yaml": "the configuration used"}
OPTIONAL_FILES = ("events.jsonl", "instances.csv", "thermal.ply", "overlay_last.png")


@dataclass
class Trial:
    """One run folder's contents. Per-frame arrays share one index (frame order)."""

    run_dir: Path
    meta: dict  # trial.json
    summary: dict  # summary.json
    config_text: str  # config.yaml as written
    frame: NDArray[np.int64]  # (F,) source frame index
    t: NDArray[np.float64]  # (F,) s, source clock
    tracked: NDArray[np.bool_]  # (F,) a head pose was used
    yaw_deg: NDArray[np.float64]  # (F,) world-frame heading; NaN without a pose
    pitch_deg: NDArray[np.float64]  # (F,) positive looks down; NaN without a pose
    gaze_speed: NDArray[np.float64]  # (F,) deg/s; NaN where unknown
    head_xyz: NDArray[np.float64]  # (F, 3) world, metres; NaN without a pose
    current_id: NDArray[np.int64]  # (F,) the OOI stage's current instance, -1 for none
    ooi_type: list[str]  # (F,) inferred type so far ("" none)
    discovered: NDArray[np.float64]  # (F,) discovered instances of the type (NaN: no OOI stage)
    instances: NDArray[np.float64]  # (F,) instances of the type
    coverage: NDArray[np.float64]  # (F,) % of the seen scene the gaze reached
    alert: NDArray[np.bool_]  # (F,)
    truth_looking_at: list[str]  # (F,) simulated: object looked at and visible from the head ("" none)
    events: list[dict] = field(default_factory=list)
    truth_yaw_deg: Optional[NDArray[np.float64]] = None  # (F,) simulated: the true head yaw; None: not in the trace
    truth_pitch_deg: Optional[NDArray[np.float64]] = None  # (F,) ... the true pitch

    @property
    def period(self) -> float:
        """s, one frame's duration (the median step; 1 / fps for a single frame)."""
        if len(self.t) > 1:
            return float(np.median(np.diff(self.t)))
        fps = float(self.meta.get("fps") or 0.0)
        return 1.0 / fps if fps > 0 else 0.0

    @property
    def gaze_dir(self) -> NDArray[np.float64]:
        """(F, 3) unit gaze direction (head +x) in the world frame, from yaw and pitch (R = Rz(yaw) Ry(pitch) Rx(roll):
        its first column); NaN without a pose."""
        y, p = np.radians(self.yaw_deg), np.radians(self.pitch_deg)
        return np.stack([np.cos(p) * np.cos(y), np.cos(p) * np.sin(y), -np.sin(p)], axis=1)

    @property
    def t0(self) -> float:
        return float(self.t[0]) if len(self.t) else 0.0

    @property
    def has_truth(self) -> bool:
        return self.meta.get("truth_objects") is not None


def _col(rows: list[dict], key: str, dtype=float, missing=np.nan) -> NDArray:
    return np.array([dtype(r[key]) if r[key] != "" else missing for r in rows], dtype=np.float64 if dtype is float else dtype)


def _ids(rows: list[dict], key: str) -> NDArray[np.int64]:
    return np.array([int(r[key]) if r[key] != "" else -1 for r in rows], dtype=np.int64)


def load_trial(run_dir: Union[str, Path], *, without_summary: bool = False) -> Trial:
    """Read a run folder; RunFolderError names every missing file (or an older format) and how to remake it.
    without_summary: summary.json may be missing (an exporter that runs before it, e.g. aoi_metrics.csv's)."""
    run = Path(run_dir)
    if not run.is_dir():
        raise RunFolderError(f"{run}: not a folder (give the --out folder of `hpt4m process`)")
    missing = [f"{n} ({what})" for n, what in REQUIRED_FILES.items() if not (run / n).is_file()
               and not (without_summary and n == "summary.json")]
    if missing:
        older = (run / "frames.csv").is_file() and not (run / TRACE_FILE).is_file()
        hint = ("it was written by an older hpt4m; " if older else "") + "run `hpt4m process SOURCE --out DIR` again"
        raise RunFolderError(f"{run}: missing {', '.join(missing)}; {hint}")
    try:
        meta = json.loads((run / TRIAL_FILE).read_text())
        summary = json.loads((run / "summary.json").read_text()) if (run / "summary.json").is_file() else {}
    except json.JSONDecodeError as e:
        raise RunFolderError(f"{run}: a JSON file is corrupt: {e}") from None
    if meta.get("format") != TRACE_FORMAT:
        raise RunFolderError(f"{run / TRIAL_FILE}: format {meta.get('format')!r}, this hpt4m reads {TRACE_FORMAT!r}; "
                             "run `hpt4m process` again")
    with open(run / TRACE_FILE, newline="") as fh:
        rows = list(csv.DictReader(fh))
    if rows and not set(TRACE_COLUMNS) <= set(rows[0]):
        raise RunFolderError(f"{run / TRACE_FILE}: columns of an older format; run `hpt4m process` again")
    events: list[dict] = []
    if (run / "events.jsonl").is_file():
        events = [json.loads(ln) for ln in (run / "events.jsonl").read_text().splitlines() if ln.strip()]
    head = np.stack([_col(rows, k) for k in ("hx", "hy", "hz")], axis=1) if rows else np.zeros((0, 3))
    return Trial(
        run_dir=run, meta=meta, summary=summary, config_text=(run / "config.yaml").read_text(),
        frame=np.array([int(r["frame"]) for r in rows], dtype=np.int64), t=_col(rows, "t"),
        tracked=np.array([r["tracked"] == "1" for r in rows], dtype=bool), yaw_deg=_col(rows, "yaw_deg"),
        pitch_deg=_col(rows, "pitch_deg"), gaze_speed=_col(rows, "gaze_speed_deg_s"), head_xyz=head,
        current_id=_ids(rows, "current_id"),
        ooi_type=[r["ooi_type"] for r in rows], discovered=_col(rows, "discovered"), instances=_col(rows, "instances"),
        coverage=_col(rows, "coverage_percent"), alert=np.array([r["alert"] == "1" for r in rows], dtype=bool),
        truth_looking_at=[r["truth_looking_at"] for r in rows], events=events,
        **({"truth_yaw_deg": _col(rows, "truth_yaw_deg"), "truth_pitch_deg": _col(rows, "truth_pitch_deg")}
           if rows and "truth_yaw_deg" in rows[0] and any(r["truth_yaw_deg"] for r in rows) else {}),
    )


def optional_file(trial: Trial, name: str) -> Optional[Path]:
    """The path of an optional run file when it is there."""
    p = trial.run_dir / name
    return p if p.is_file() else None
