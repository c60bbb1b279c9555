"""Evaluate the 3D attention target against simulator truth (GFIE-style): on every frame of a fixation, the point the
map says is attended (the attended ROI's centre; and the gaze's first measured surface) against where the true gaze
ray meets the world: 3D distance (m), angle seen from the head (deg), median, p90 and the share within 0.10 m, for
the true and the tracked pose. Anchor: Hu et al., IEEE TIM 2022 reach 0.307 m and 19.8 deg from single RGB-D images
(a different input)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from hpt4m_app.commands.common import (add_sensor_arguments, add_source_arguments, config_from_args, frames_of,
                                       source_options)
from hpt4m_app.commands.progress import Progress

HELP = "3D attention target: attended point vs the truly fixated one (distance, angle) per pose"


def add_arguments(p: argparse.ArgumentParser) -> None:
    from hpt4m.thermal.occlusion import occlusion_names
    from hpt4m.tracking import tracker_names

    add_source_arguments(p)
    p.add_argument("--json", dest="json_out", required=True, metavar="OUT.json", help="write the metrics here")
    p.add_argument("--pose", action="append", choices=("truth", "tracked"),
                   help="head pose(s) driving the map (default: both)")
    p.add_argument("--tracker", choices=tracker_names(), help="override config tracker.kind (face for a bare head)")
    p.add_argument("--occlusion", choices=occlusion_names(), help="override thermal.occlusion")
    p.add_argument("--frames", type=int, default=0, help="stop after N source frames (0 = all)")
    p.add_argument("--stride", type=int, default=1, help="use every Nth frame (seekable sources skip the rest unread)")
    add_sensor_arguments(p)


def run(args: argparse.Namespace) -> int:
    from hpt4m.errors import SourceError
    from hpt4m.evaluation.target import evaluate_target
    from hpt4m.sources import open_source

    cfg = config_from_args(args)
    if args.tracker:
        cfg.tracker.kind = args.tracker
    if args.occlusion:
        cfg.thermal.occlusion = args.occlusion
    opts = source_options(args)
    stride = max(1, args.stride)
    poses = tuple(dict.fromkeys(args.pose or ("truth", "tracked")))
    with open_source(args.source, **opts) as src:
        if not src.has_truth:
            raise SourceError(f"{args.source}: eval target needs ground truth (a synthetic: source or a recording of one)")
        n_src = src.frame_count if not args.frames else min(args.frames, src.frame_count or args.frames)
        with Progress(-(-n_src // stride) if n_src else None, desc="eval target", verb="evaluated") as bar:
            res = evaluate_target(frames_of(src, args.frames, stride), cfg, poses=poses, progress=bar.update)
    res.update(source=args.source, tracker=cfg.tracker.kind, stride=stride, source_frames=n_src,
               sensor_overrides=opts.get("sensor", {}))
    Path(args.json_out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.json_out).write_text(json.dumps(res, indent=2))
    print(format_table(res))
    return 0


def format_table(res: dict) -> str:
    """The summary as a text table: one row per pose and prediction."""
    fmt = lambda v, k=1.0, d=1: "-" if v is None else f"{v * k:.{d}f}"
    lines = [f"{res.get('source', '')}: tracker {res.get('tracker', '')}, occlusion {res['occlusion']}, "
             f"{res['frames']} frames",
             f"{'pose':8s} {'point':9s} {'fix.frames':>10s} {'cover %':>8s} {'median cm':>9s} {'p90 cm':>7s} "
             f"{'<=10cm %':>8s} {'median deg':>10s} {'p90 deg':>8s}"]
    for pose, r in res["pose"].items():
        for k in ("gaze_hit", "roi"):
            s = r[k]
            lines.append(f"{pose:8s} {k:9s} {s['frames']:10d} {fmt(s['coverage'], 100):>8s} {fmt(s['median_m'], 100):>9s} "
                         f"{fmt(s['p90_m'], 100):>7s} {fmt(s['within_share'], 100):>8s} {fmt(s['median_deg'], 1, 2):>10s} "
                         f"{fmt(s['p90_deg'], 1, 2):>8s}")
    a = res["anchor"]
    lines.append(f"anchor: {a['distance_m']} m, {a['angle_deg']} deg ({a['source']}: a different input)")
    if res.get("note"):
        lines.append(f"note: {res['note']}")
    return "\n".join(lines)
