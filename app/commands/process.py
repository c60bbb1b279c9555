"""Run the engine headless over a source and write its results: per-frame CSV, thermal PLY, ROI crops, summary."""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path
from typing import Callable

import numpy as np

from app.commands.common import add_source_arguments, config_from_args, source_options

HELP = "run the engine headless: pose/timing CSV, thermal cloud PLY, ROI crops, summary JSON"

# Extra per-run writers, e.g. the OOI stage's per-instance CSV: hook(out_dir, engine, results_summary) -> None
EXTRA_WRITERS: list[Callable] = []

from hpt4m.ooi.stage import write_ooi_outputs  # noqa: E402  (instances.csv, events.jsonl)

EXTRA_WRITERS.append(write_ooi_outputs)


def add_arguments(p) -> None:
    add_source_arguments(p)
    p.add_argument("--out", required=True, help="output folder (created)")
    p.add_argument("--frames", type=int, default=0, help="stop after N frames (0 = all)")
    p.add_argument("--pose", choices=("truth", "tracked"), help="override thermal.pose")
    p.add_argument("--crops-every", type=int, default=30, help="save the ROI crops of every Nth frame (0 = last frame only)")
    p.add_argument("--mcap", metavar="OUT.mcap", help="also write the trial as MCAP with Foxglove's schemas")
    p.add_argument("--video", metavar="OUT.mp4", help="also write the camera view with the overlays burned in")
    p.add_argument("--report", action="store_true", help="also write report.html (the trial report) into --out")


def run(args) -> int:
    import cv2
    from tqdm import tqdm

    from hpt4m.config import save_config
    from hpt4m.engine import Engine
    from hpt4m.geometry import R_to_quat
    from hpt4m.sources import open_source
    from hpt4m.thermal import roi_crop, thermal_overlay, write_thermal_ply

    cfg = config_from_args(args)
    if args.pose:
        cfg.thermal.pose = args.pose
    out = Path(args.out)
    (out / "rois").mkdir(parents=True, exist_ok=True)
    save_config(cfg, out / "config.yaml")
    engine = Engine(cfg)
    exporters: list = []
    try:
        stages = ("track", "thermal", "rois", "ooi", "total")
        n, n_pose, last = 0, 0, None
        tot = {k: 0.0 for k in stages}
        with open_source(args.source, **source_options(args)) as src, open(out / "frames.csv", "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["index", "timestamp", "tracked", "reason", "x", "y", "z", "qw", "qx", "qy", "qz", "confidence",
                        "warm_voxels", "rois", "motion_factor"] + [f"{k}_ms" for k in stages])
            total = src.frame_count if not args.frames else min(args.frames, src.frame_count or args.frames)
            exporters = _exporters(args, out, engine, float(src.fps or 0.0))
            for f in tqdm(src, total=total, file=sys.stderr, unit="frame", desc="process"):
                if args.frames and n >= args.frames:
                    break
                r = engine.step(f)
                n += 1
                p = r.pose
                pose_cols = [""] * 8
                if p is not None:
                    n_pose += 1
                    q = R_to_quat(p.T_camera_head[:3, :3])
                    pose_cols = [*np.round(p.T_camera_head[:3, 3], 5), *np.round(q, 6), round(p.confidence, 4)]
                w.writerow([f.index, f"{f.timestamp:.6f}", int(p is not None), r.track.reason, *pose_cols, len(r.voxel_heat),
                            len(r.rois), round(r.motion_factor, 3)] + [f"{r.timings_ms.get(k, 0.0):.3f}" for k in stages])
                for k in stages:
                    tot[k] += r.timings_ms.get(k, 0.0)
                if args.crops_every and f.index % args.crops_every == 0:
                    _save_crops(out / "rois", f, r, roi_crop, cv2)
                for ex in exporters:
                    ex.write(r)
                last = r
        if last is not None:
            _save_crops(out / "rois", last.frame, last, roi_crop, cv2)
            img = thermal_overlay(last.frame.color, last.frame.intrinsics, last.T_world_camera, last.voxel_centres,
                                  last.voxel_heat, voxel_size=cfg.thermal.voxel_size, rois=last.rois)
            cv2.imwrite(str(out / "overlay_last.png"), cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
        centres, heat, colors = engine.thermal.voxels(min_heat=-1.0)  # every voxel: cold ones keep their camera colour
        write_thermal_ply(out / "thermal.ply", centres, colors, heat)
        summary = {
            "source": args.source, "frames": n, "pose_rate": n_pose / max(n, 1), "voxels": int(len(heat)),
            "warm_voxels": int((heat > 0).sum()), "max_heat": float(heat.max()) if len(heat) else 0.0,
            "mean_ms": {k: v / max(n, 1) for k, v in tot.items()},
            "rois_last_frame": [{"box": list(r.box), "total_heat": r.total_heat, "n_voxels": r.n_voxels,
                                 "centroid_world": [float(x) for x in r.centroid_world]} for r in (last.rois if last else [])],
            "files": ["frames.csv", "thermal.ply", "rois/", "overlay_last.png", "config.yaml"],
        }
        for hook in EXTRA_WRITERS:
            hook(out, engine, summary)
        for ex in exporters:
            summary["files"].extend(ex.close(summary))
        exporters = []
        (out / "summary.json").write_text(json.dumps(summary, indent=2))
        if args.report:
            from hpt4m.report import write_report

            summary["files"].append(str(write_report(out).relative_to(out)))
            (out / "summary.json").write_text(json.dumps(summary, indent=2))
        print(f"processed {n} frames -> {out} ({summary['warm_voxels']} warm voxels, pose {100 * summary['pose_rate']:.0f}% of frames)")
    finally:
        for ex in exporters:  # a failed run still closes its files
            ex.close({})
        engine.close()  # join the OOI threads before exit
    return 0


def _exporters(args, out: Path, engine, fps: float) -> list:
    """The run's exporters: the attention trace (the report reads it), and MCAP / video when asked for."""
    from hpt4m.export.base import ExportContext
    from hpt4m.export.trace import TraceExporter

    def ctx(**options):
        return ExportContext(out_dir=out, config=engine.config, source=args.source, fps=fps, engine=engine, options=options)

    exporters = [TraceExporter(ctx())]
    if args.mcap:
        from hpt4m.export.mcap import McapExporter

        exporters.append(McapExporter(ctx(path=args.mcap)))
    if args.video:
        from hpt4m.export.video import VideoExporter

        exporters.append(VideoExporter(ctx(path=args.video)))
    return exporters


def _save_crops(folder: Path, frame, result, roi_crop, cv2) -> None:
    for roi in result.rois:
        crop = roi_crop(frame.color, roi)
        cv2.imwrite(str(folder / f"frame{frame.index:06d}_roi{roi.rank}.png"), cv2.cvtColor(crop, cv2.COLOR_RGB2BGR))
