"""Evaluate clustered-OOI discrimination (thesis 4.3): slice search vs the 100% slice vs the instantaneous ROI.

    hpt4m eval clustered synthetic:clustered --json out.json [--classifier onnx] [--model M.onnx] [--pose truth]

Per dwell episode, the subject's object against the class chosen by (i) slice search, (ii) the 100% slice
(the non-thermal map) and (iii) the instantaneous ROI; prints each accuracy and the thesis Table 1 style
table (mean score of each class at each slice level while the subject looks at one object).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from .common import add_live_argument, add_ooi_eval_arguments, apply_ooi_eval_arguments, config_from_args

HELP = "clustered OOIs vs ground truth: slice search / 100% slice / instant ROI accuracy, Table 1"


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_ooi_eval_arguments(p)
    p.add_argument("--classifier", choices=("classic", "onnx"), default="onnx", help="classifier (default onnx)")
    p.add_argument("--every", type=int, default=5, help="sample every N-th frame of a dwell (default 5)")
    p.add_argument("--settle", type=float, default=1.5, help="skip this long at the start of each dwell (s, default 1.5)")
    p.add_argument("--min-dwell", type=float, default=2.0, help="shortest episode (s, default 2)")
    p.add_argument("--no-mask", action="store_true", help="classify whole ROI boxes (no greying outside the cluster)")
    p.add_argument("--reset-each-dwell", action="store_true",
                   help="diagnostic: forget the heat whenever the subject turns to a new object")
    p.add_argument("--no-stage", action="store_true", help="do not run (and judge) the live OOI stage's current instance")
    add_live_argument(p)


def run(args: argparse.Namespace) -> int:
    from hpt4m_app.live import live_clustered
    from hpt4m.errors import HPT4MError
    from hpt4m.evaluation.clustered import LIVE_METHODS, METHODS, run_clustered
    from hpt4m.sources import open_source

    cfg = config_from_args(args)
    cfg.ooi.classifier = args.classifier
    opts = apply_ooi_eval_arguments(args, cfg)
    if args.live and (args.reset_each_dwell or args.no_stage or args.step != 1):
        raise HPT4MError("--live judges the stage as serve runs it: leave out --reset-each-dwell, --no-stage and --step")
    if args.live and args.no_mask:
        cfg.ooi.search_masked = False
    source = open_source(args.source, **opts)
    if args.live:
        try:
            episodes, live = live_clustered(source, cfg, frames=args.frames, min_dwell=args.min_dwell, settle=args.settle)
        finally:
            source.close()
        return report(args, cfg, episodes, live.seconds, live.summary(), LIVE_METHODS)
    try:
        episodes, seconds = run_clustered(source, cfg, frames=args.frames, min_dwell=args.min_dwell, settle=args.settle,
                                          every=args.every, step=args.step, masked=False if args.no_mask else None,
                                          reset_each_dwell=args.reset_each_dwell, stage=not args.no_stage)
    finally:
        source.close()
    return report(args, cfg, episodes, seconds, {"mode": "sync"}, METHODS)


def report(args: argparse.Namespace, cfg, episodes, seconds: float, run_info: dict, methods) -> int:
    """Write the JSON and print the tables and accuracies of a sync or live run."""
    from hpt4m.config import save_config
    from hpt4m.evaluation.clustered import METHODS, clustered_metrics, format_table
    from hpt4m.export.summary_json import write_json

    levels = sorted({100.0, *map(float, cfg.ooi.slice_levels)})
    m = clustered_metrics(episodes, levels, methods)
    metrics = {"source": args.source, "pose": cfg.thermal.pose, "classifier": cfg.ooi.classifier,
               "model": cfg.ooi.model if cfg.ooi.classifier == "onnx" else None,
               "masked": False if args.no_mask else bool(cfg.ooi.search_masked),  # what run_clustered used
               "reset_each_dwell": args.reset_each_dwell, "seconds": round(seconds, 1), **run_info, **m}
    out = Path(args.json)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_json(out, metrics)
    save_config(cfg, out.with_suffix(".config.yaml"))
    for target, rows in m["table"].items():
        print(format_table(rows, levels, target) + "\n")
    acc = m["accuracy"]
    print(f"{args.source}: {m['episodes']} episodes, accuracy " + ", ".join(
        f"{k} {'-' if acc[k] is None else f'{100 * acc[k]:.0f}%'}" for k in METHODS) + f" -> {out}")
    ci = m["current_instance"]
    if ci is not None:
        print(f"live OOI stage, {ci['frames']} dwell frames: the looked-at object is the current instance in "
              f"{100 * ci['target']:.0f}%, another in {100 * ci['other']:.0f}%, none in {100 * ci['none']:.0f}%")
    return 0
