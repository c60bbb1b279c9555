"""Evaluate the search mission (thesis 4.1): OOI type, discovery precision / recall, the hidden object's alert.

    hpt4m eval search synthetic:search-room --json out.json [--pose truth] [--frames N] [--max-range M]

Writes ooi_type / true_type / type_right, precision, recall (discovered = the subject dwelt >= 1 s on it
while it was visible from the head), hidden_flagged, the instance table and the events; the CSV of the
instance table and the events JSON lines go next to it (out.instances.csv, out.events.jsonl).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from .common import add_live_argument, add_ooi_eval_arguments, apply_ooi_eval_arguments, config_from_args, is_synthetic

HELP = "search mission vs ground truth: OOI type, discovery precision / recall, hidden object flagged"


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_ooi_eval_arguments(p)
    p.add_argument("--classifier", choices=("classic", "onnx"), help="override ooi.classifier")
    p.add_argument("--max-range", type=float, metavar="M",
                   help="synthetic sources: override the scene's sensor depth range (metres); camera.depth_max "
                        "follows the sensor range either way")
    p.add_argument("--dwell", type=float, default=1.0, help="truth dwell time that counts as a discovery (s, default 1)")
    add_live_argument(p)


def run(args: argparse.Namespace) -> int:
    from hpt4m_app.live import live_search
    from hpt4m.config import save_config
    from hpt4m.evaluation.search import run_search, search_metrics
    from hpt4m.export.events_jsonl import write_events_jsonl
    from hpt4m.export.instances_csv import write_instances_csv
    from hpt4m.export.summary_json import write_json
    from hpt4m.sources import open_source
    from hpt4m.sources.depth_range import fit_depth_range

    cfg = config_from_args(args)
    if args.classifier:
        cfg.ooi.classifier = args.classifier
    opts = apply_ooi_eval_arguments(args, cfg)
    if args.max_range and is_synthetic(args.source):
        opts["sensor"] = {"range": {"max_range": float(args.max_range)}}
    if args.max_range:
        cfg.camera.depth_max = float(args.max_range)
    source = open_source(args.source, **opts)
    if not args.max_range:
        fit_depth_range(cfg, source)  # the engine keeps what the camera returns (as serve does)
    try:
        run_ = live_search(source, cfg, frames=args.frames, step=args.step) if args.live else run_search(source, cfg, frames=args.frames,
                                                                                          step=args.step)
    finally:
        source.close()
    metrics = {"source": args.source, "pose": cfg.thermal.pose, "classifier": cfg.ooi.classifier,
               "frames": run_.frames, "seconds": round(run_.seconds, 1), **run_.summary,
               **search_metrics(run_.stage, run_.records, run_.objects, dwell=args.dwell, radius=cfg.ooi.instance_radius),
               "events": [e.to_dict() for e in run_.stage.map.events]}
    out = Path(args.json)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_json(out, metrics)
    write_instances_csv(out.with_suffix(".instances.csv"), run_.stage.map)
    write_events_jsonl(out.with_suffix(".events.jsonl"), run_.stage.map.events)
    save_config(cfg, out.with_suffix(".config.yaml"))
    print(f"{args.source}: type {metrics['ooi_type']} ({'right' if metrics['type_right'] else 'WRONG'}, truth "
          f"{metrics['true_type']}), precision {metrics['precision']}, recall {metrics['recall']}, discovered "
          f"{metrics['discovered_ratio']}, hidden flagged {metrics['hidden_flagged']}, {run_.frames} frames in "
          f"{metrics['seconds']} s{' live' if args.live else ''} -> {out}")
    return 0

