"""Benchmark the engine on a source: per-stage ms (median, p95) and pipeline fps."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from hpt4m_app.commands.common import add_source_arguments, config_from_args, is_synthetic, source_options
from hpt4m.errors import ConfigError, SourceError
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
    p.add_argument("--resolution", metavar="WxH", type=_resolution,
                   help="synthetic sources: render at this size (e.g. 848x480, 1280x720; intrinsics scaled, same field of view)")
    p.add_argument("--floor", action="store_true",
                   help="also time ThermalMap.update against the floor of any map update (unproject + voxel keys + "
                        "unique) on the same frames and poses, alternately, and report the ratio")
    p.add_argument("--pipelined", action="store_true",
                   help="track each frame ahead on a read-ahead worker with the tracker in a process of its own, as "
                        "serve runs it, and report the throughput (timed frames per wall-clock second) and the CPU "
                        "a frame of the engine's process and the tracker's")


def _resolution(text: str) -> tuple[int, int]:
    """'848x480' -> (848, 480); argparse prints the message as a usage error."""
    parts = text.lower().split("x")
    if len(parts) != 2 or not all(q.strip().isdigit() for q in parts):
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT such as 1280x720, got {text!r}")
    w, h = int(parts[0]), int(parts[1])
    if not (16 <= w <= 8192 and 16 <= h <= 8192):
        raise argparse.ArgumentTypeError(f"expected a width and height of 16..8192 pixels, got {w}x{h}")
    return w, h


def run(args) -> int:
    from hpt4m.bench import bench_engine, bench_pipelined
    from hpt4m.engine import Engine
    from hpt4m.sources import open_source

    cfg = config_from_args(args)
    if args.pose:
        cfg.thermal.pose = args.pose
    if args.occlusion:
        cfg.thermal.occlusion = args.occlusion
    n = args.frames + args.warmup
    opts = source_options(args)
    if args.resolution:
        if not is_synthetic(args.source):
            raise SourceError(f"{args.source}: --resolution renders the simulator at another size; a recorded or "
                              "live source has its own (drop --resolution)")
        opts["width"], opts["height"] = args.resolution
    with open_source(args.source, **opts) as src:
        frames = []  # read first so that rendering / decoding is not timed
        with Progress(min(n, src.frame_count or n), desc="reading", verb="read") as bar:
            for f in src:
                frames.append(f)
                bar.update()
                if len(frames) >= n:
                    break
    if args.pipelined and args.floor:
        raise ConfigError("--floor times the thermal map one stage after another: run it without --pipelined")
    engine = Engine(cfg, tracker_process=args.pipelined)
    try:
        with Progress(len(frames), desc="bench", verb="timed") as bar:
            if args.pipelined:
                res = bench_pipelined(engine, frames, warmup=args.warmup, progress=bar.update)
            else:
                res = bench_engine(engine, frames, warmup=args.warmup, progress=bar.update, floor=args.floor)
        res["source"] = args.source
        res["resolution"] = f"{frames[0].intrinsics.width}x{frames[0].intrinsics.height}" if frames else None
        text = json.dumps(res, indent=2)
        if args.json_out:
            Path(args.json_out).parent.mkdir(parents=True, exist_ok=True)
            Path(args.json_out).write_text(text)
        for k, v in res["stages_ms"].items():
            if v:
                print(f"{k:22s} median {v['median']:7.2f} ms   p95 {v['p95']:7.2f} ms")
        if args.pipelined:
            cpu = res["cpu_ms_per_frame"]
            print(f"pipelined {res['fps']:.1f} fps (timed frames per wall-clock second, tracked ahead"
                  f"{' in the tracker process' if res['tracker_process'] else ''}); CPU a frame: engine process "
                  f"{cpu['engine_process']:.1f} ms, its children (the tracker, the candidate pass) {cpu['children']:.1f} ms"
                  if res["fps"] else "no timed frames")
        else:
            print(f"pipeline {res['pipeline_fps']:.1f} fps (median total), {res['cpu_fps']:.1f} fps in CPU time"
                  if res["pipeline_fps"] and res["cpu_fps"] else "no timed frames")
        pt = res.get("people_tracked")
        if pt:
            print(f"people tracked per frame: median {pt['median']:g} (min {pt['min']}, max {pt['max']})")
        fl = res.get("thermal_floor")
        if fl and fl["ratio"]:
            print(f"thermal update {fl['update_ms']['median']:.2f} ms / floor {fl['floor_ms']['median']:.2f} ms "
                  f"= {fl['ratio']:.2f}x wall, {fl['cpu_update_ms']['median']:.2f} / {fl['cpu_floor_ms']['median']:.2f} "
                  f"ms = {fl['cpu_ratio']:.2f}x CPU (medians of {fl['frames']} frames, timed alternately)")
    finally:
        engine.close()  # join the OOI threads before exit
    return 0
