"""Evaluate the thermal map against simulator ground truth: landing error, switch time, x-ray heat per occlusion option."""

from __future__ import annotations

import json
from pathlib import Path

from hpt4m_app.commands.common import (add_sensor_arguments, add_source_arguments, config_from_args, frames_of,
                                       source_options)
from hpt4m_app.commands.progress import Progress
from hpt4m.thermal.occlusion import occlusion_names

HELP = "thermal map: landing error, switch time, x-ray heat fraction for each occlusion option"


def add_arguments(p) -> None:
    add_source_arguments(p)
    p.add_argument("--json", dest="json_out", required=True, help="write the metrics here")
    p.add_argument("--pose", choices=("truth", "tracked"), default="tracked", help="head pose driving the map")
    p.add_argument("--occlusion", action="append", choices=occlusion_names(),
                   help="occlusion option(s) to run (default: every registered one)")
    p.add_argument("--frames", type=int, default=0, help="stop after N source frames (0 = all)")
    p.add_argument("--stride", type=int, default=1, help="use every Nth frame (seekable sources skip the rest unread; "
                   "heating is time-based, so a stride of 2 is a 15 fps run)")
    p.add_argument("--settle", type=float, default=1.5, help="seconds into a dwell before landing error counts")
    p.add_argument("--plot", metavar="OUT.png", help="plot the landing error per dwell frame, with its floor")
    p.add_argument("--target", type=float, help="draw this landing target (m) on the plot")
    p.add_argument("--saliency-every", type=int, default=10, metavar="N",
                   help="score the maps' camera views with the saliency metrics on every Nth used frame (0 = off)")
    p.add_argument("--mode", action="append", choices=("thermal", "accumulated", "instant"),
                   help="map mode(s) the saliency metrics score (default: every mode; landing and switch use "
                   "thermal.mode)")
    add_sensor_arguments(p)


def run(args) -> int:
    from hpt4m.errors import SourceError
    from hpt4m.evaluation.thermal import evaluate_thermal, plot_landing, sim_caster
    from hpt4m.sources import open_source

    cfg = config_from_args(args)
    opts = source_options(args)
    with open_source(args.source, **opts) as src:
        if not src.has_truth:
            raise SourceError(f"{args.source}: eval thermal needs ground truth (a synthetic: source or a recording of one)")
        stride = max(1, args.stride)
        n_src = src.frame_count if not args.frames else min(args.frames, src.frame_count or args.frames)
        total = -(-n_src // stride) if n_src else None

        with Progress(total, desc="eval thermal", verb="evaluated") as bar:
            res = evaluate_thermal(frames_of(src, args.frames, stride), cfg, pose=args.pose, occlusions=args.occlusion,
                                   cast=sim_caster(src), settle_s=args.settle, progress=bar.update,
                                   saliency_every=max(0, args.saliency_every),
                                   modes=args.mode or ("thermal", "accumulated", "instant"))
    res["source"] = args.source
    res["stride"] = stride
    res["source_frames"] = n_src
    res["sensor_overrides"] = opts.get("sensor", {})
    Path(args.json_out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.json_out).write_text(json.dumps(res, indent=2))
    if args.plot:
        plot_landing(res, args.plot, target_m=args.target, title=f"{args.source}: landing error ({res['pose']} pose)")
    for occ, r in res["occlusion"].items():
        le, sw = r["landing_error_m"], r["switch_time_s"]
        fmt = lambda v, k=1.0, d=3: "-" if v is None else f"{v * k:.{d}f}"
        print(f"{occ:13s} landing {fmt(le['mean'], 100, 1)} cm mean / {fmt(le['max'], 100, 1)} cm max "
              f"(floor {fmt(r['landing_floor_m']['mean'], 100, 1)} cm, "
              f"visible {fmt(r['landing_floor_visible_m']['mean'], 100, 1)} cm, "
              f"off it {fmt(r['landing_offset_visible_m']['mean'], 100, 1)} cm)   "
              f"switch {fmt(sw['mean'], 1, 2)} s   x-ray {fmt(r['xray_heat_fraction'], 100, 2)} %")
        if "subject_heat_fraction" in r:
            print(f"{'':13s} subject mask: heat on the subject {fmt(r['subject_heat_fraction'], 100, 2)} %, subject "
                  f"missed {fmt(r['subject_missed_fraction'], 100, 2)} %, objects masked "
                  f"{fmt(r['object_masked_fraction'], 100, 2)} %, room/furniture masked "
                  f"{fmt(r['other_masked_fraction'], 100, 2)} %")
    if "saliency" in res:
        from hpt4m.evaluation.saliency import format_saliency

        print(format_saliency(res["saliency"]))
    return 0
