"""The face tracker on a search scene, split by phase: the dwells, the search (to the end of the last dwell) and the
rest, with the pitch error per dwell, and a plot of tracked vs true yaw and pitch (the README's
docs/face-search-room-facing.png).

    python scripts/face_tracking_phases.py synthetic:face-search-room-facing --plot docs/face-search-room-facing.png
    python scripts/face_tracking_phases.py synthetic:face-search-room-facing --config F --frames 620

`hpt4m eval tracking` gives the whole run's figures; this script reads the same records by phase.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from hpt4m.config import load_config
from hpt4m.evaluation.tracking import frame_errors, run_tracker
from hpt4m.geometry import R_to_euler
from hpt4m.sources import open_source
from hpt4m.tracking import make_tracker


def _pitch_deg(T_world_camera, T_camera_head) -> float:
    return float(np.degrees(R_to_euler((T_world_camera @ T_camera_head)[:3, :3])[1]))


def _phase(err, states, true_pitch, pitch, m) -> dict:
    a = err.angular_error_deg[m]
    ok = np.isfinite(a)
    st = np.asarray(states)[m]
    out = {"frames": int(m.sum()), "tracked": round(float(ok.mean()), 3), "face": round(float(np.mean(st == "face")), 3),
           "depth_only": round(float(np.mean(st == "depth-only")), 3),
           "within_15deg": round(float((np.nan_to_num(a, nan=1e9) <= 15).mean()), 3)}
    if ok.any():
        out.update(mean_deg=round(float(np.nanmean(a)), 2), p95_deg=round(float(np.nanpercentile(a, 95)), 2),
                   pitch_error_deg=round(float(np.nanmean(pitch[m] - true_pitch[m])), 2))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("source")
    ap.add_argument("--config", help="config YAML (tracker.kind is set to face)")
    ap.add_argument("--frames", type=int)
    ap.add_argument("--plot", metavar="OUT.png")
    args = ap.parse_args()
    cfg = load_config(args.config)
    cfg.tracker.kind = "face"
    src = open_source(args.source)
    try:
        recs = run_tracker(src, make_tracker(cfg.tracker), frames=args.frames)
        labels = [src.sim.trajectory.state(r.timestamp).looking_at for r in recs]
    finally:
        src.close()
    err = frame_errors(recs)
    true_pitch = np.array([_pitch_deg(r.T_world_camera, r.T_true) for r in recs])
    pitch = np.array([np.nan if r.T_tracked is None else _pitch_deg(r.T_world_camera, r.T_tracked) for r in recs])
    dwell = np.array([n is not None for n in labels])
    search = np.arange(len(recs)) <= (np.flatnonzero(dwell).max() if dwell.any() else -1)
    out = {name: _phase(err, err.states, true_pitch, pitch, m) for name, m in (("dwells", dwell), ("search", search), ("after", ~search))}
    for n in sorted({n for n in labels if n}):
        out[n] = _phase(err, err.states, true_pitch, pitch, np.array([x == n for x in labels]))
    print(json.dumps(out, indent=1))
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(3, 1, figsize=(11, 8), sharex=True)
        ax[0].plot(err.t, err.yaw_true_deg, lw=1.5, label="true yaw")
        ax[0].plot(err.t, err.yaw_true_deg + err.yaw_error_deg, lw=1.0, label="tracked yaw")  # on the truth's branch
        ax[0].set_ylabel("yaw (deg, world)")
        ax[1].plot(err.t, true_pitch, lw=1.5, label="true pitch (down +)")
        ax[1].plot(err.t, pitch, lw=1.0, label="tracked pitch")
        ax[1].set_ylabel("pitch (deg)")
        ax[2].plot(err.t, err.angular_error_deg, color="tab:red", lw=0.8, label="rotation error")
        ax[2].set_ylabel("error (deg)")
        ax[2].set_ylim(0, 60)
        ax[2].set_xlabel("time (s)")
        edges = np.diff(dwell.astype(int))
        for a in ax:
            for i in np.flatnonzero(edges):
                a.axvline(err.t[i], color="tab:green" if edges[i] > 0 else "k", lw=0.6)
            a.legend(loc="upper left")
            a.grid(alpha=0.3)
        ax[0].set_title(f"{args.source}: face tracker vs truth (green / black: a dwell starts / ends)")
        fig.tight_layout()
        fig.savefig(args.plot, dpi=80)


if __name__ == "__main__":
    main()
