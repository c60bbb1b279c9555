"""Benchmark the engine on a source: per-stage ms (median, p95) and pipeline fps."""

from __future__ import annotations

import json
from pathlib import Path

from hpt4m_app.commands.common import add_source_arguments, config_from_args, source_options
from hpt4m_app.commands.progress import Progress
from hpt4m.thermal.occlusion import occlusion_names

HELP = "per-stage timings (median, p95) and pipeline fps over a run"


def add_arguments(p) -> None:
    add_source_arguments(p)
    p.add_argument("--json", dest="json_out", help="write the report here")
    p.add_argument("--frames", type=int, default=150, help="timed frames")
    p.add_argument("--warmup", type=int, default=10, help="untimed frames first")
    p.add_argument("--pose", choices=("truth", "tracked"), help="override thermal.pose")
    p.add_argument("--occlusion", choices=occlusion_names(),
                   help="override thermal.occlusion")


def run(args) -> int:
    from hpt4m.bench import bench_engine
    from hpt4m.engine import Engine
    from hpt4m.sources import open_source

    cfg = config_from_args(args)
    if args.pose:
        cfg.thermal.pose = args.pose
    if args.occlusion:
        cfg.thermal.occlusion = args.occlusion
    n = args.frames + args.warmup
    with open_source(args.source, **source_options(args)) as src:
        frames = []  # read first so that rendering / decoding is not timed
        with Progress(min(n, src.frame_count or n), desc="reading", verb="read") as bar:
            for f in src:
                frames.append(f)
                bar.update()
                if len(frames) >= n:
                    break
    engine = Engine(cfg)
    try:
        with Progress(len(frames), desc="bench", verb="timed") as bar:
            res = bench_engine(engine, frames, warmup=args.warmup, progress=bar.update)
        res["source"] = args.source
        res["resolution"] = f"{frames[0].intrinsics.width}x{frames[0].intrinsics.height}" if frames else None
        text = json.dumps(res, indent=2)
        if args.json_out:
            Path(args.json_out).parent.mkdir(parents=True, exist_ok=True)
            Path(args.json_out).write_text(text)
        for k, v in res["stages_ms"].items():
            if v:
                print(f"{k:22s} median {v['median']:7.2f} ms   p95 {v['p95']:7.2f} ms")
        print(f"pipeline {res['pipeline_fps']:.1f} fps (median total)" if res["pipeline_fps"] else "no timed frames")
    finally:
        engine.close()  # join the OOI threads before exit
    return 0
