"""Evaluate head-pose tracking against simulator ground truth.

    hpt4m eval tracking synthetic:yaw-sweep --json out.json [--plot yaw.png] [--frames N] [--no-iris]

Writes frames, tracked_fraction (and of the frames with the helmet in view), yaw_error_deg / angular_error_deg {mean, std, p95},
position_error_mm {mean, p95}, front_back_flips (frames over 90° off) and ms_per_frame
{median, p95}. Yaw is the head's heading about the simulator world's up axis.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from .common import add_sensor_arguments, add_source_arguments, config_from_args, source_options

HELP = "tracked head pose vs ground truth: yaw / rotation / position errors, flips, ms per frame"


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_source_arguments(p)
    p.add_argument("--json", required=True, metavar="OUT.json", help="write the metrics here")
    p.add_argument("--plot", metavar="OUT.png", help="tracked vs true yaw over time (PNG)")
    p.add_argument("--frames", type=int, help="only the first N frames")
    from hpt4m.tracking import tracker_names

    p.add_argument("--tracker", choices=tracker_names(), help="override config tracker.kind (any registered tracker)")
    g = add_sensor_arguments(p)
    g.add_argument("--no-tracker-iris", action="store_true", help="switch off the helmet tracker's adaptive colour ranges "
                   "(tracker.helmet.iris: false)")
    g.add_argument("--no-filter", action="store_true", help="switch off the temporal pose filter (tracker.filter.enabled: false)")


def run(args: argparse.Namespace) -> int:
    from hpt4m.config import save_config
    from hpt4m.export.summary_json import write_json
    from hpt4m.evaluation.tracking import frame_errors, plot_yaw, run_tracker, summarize
    from hpt4m.sources import open_source
    from hpt4m.tracking import make_tracker

    cfg = config_from_args(args)
    if args.tracker:
        cfg.tracker.kind = args.tracker
    if args.no_tracker_iris:
        cfg.tracker.helmet.iris = False
    if args.no_filter:
        cfg.tracker.filter.enabled = False
    opts = source_options(args)
    sensor = opts.get("sensor", {})
    source = open_source(args.source, **opts)
    try:
        tracker = make_tracker(cfg.tracker)
        records = run_tracker(source, tracker, frames=args.frames)
    finally:
        source.close()
    err = frame_errors(records)
    metrics = {"source": args.source, "tracker": cfg.tracker.kind, "sensor_overrides": sensor, **summarize(err)}
    out = Path(args.json)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_json(out, metrics)
    save_config(cfg, out.with_suffix(".config.yaml"))
    if args.plot:
        plot_yaw(err, args.plot, title=f"{args.source}: tracked vs true yaw")
    y, a = metrics["yaw_error_deg"], metrics["angular_error_deg"]
    print(
        f"{args.source}: {metrics['frames']} frames, tracked {100 * metrics['tracked_fraction']:.1f}% "
        f"({100 * metrics['tracked_fraction_of_visible']:.1f}% of {metrics['helmet_visible_frames']} with the helmet in view), "
        f"yaw error {y['mean']}° ± {y['std']}°, rotation error {a['mean']}° (p95 {a['p95']}°), "
        f"flips {metrics['front_back_flips']}, {metrics['ms_per_frame']['median']} ms/frame -> {out}"
    )
    return 0
