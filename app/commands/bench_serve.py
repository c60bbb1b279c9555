"""Measure the workbench's engine rate while it serves clients, and the frames of the source it drops.

    hpt4m bench-serve [SOURCE] --clients 1 3 --kind headless browser --seconds 10 [--json out.json]

For each client count and kind: serve the source as `hpt4m serve` does, attach the clients (headless: a
websocket client that only receives; browser: headless Chromium with software WebGL, on this machine), and
report the engine's fps, the browser updates per second and the frames dropped at 1x (frames the engine fell
behind the source's clock). Figures depend on the machine's load: say what else ran. `--preload N` serves the
source's first N frames from memory, as a camera hands them over (no PNG decode or simulator render a frame);
`--camera` streams them live through a RealSense software camera and serves that device.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from .common import add_source_arguments, config_from_args, source_options

HELP = "engine fps and dropped frames while the workbench serves N clients (headless or browser)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_source_arguments(p, required=False)
    p.add_argument("--clients", type=int, nargs="+", default=[1, 3], help="client counts to measure (default 1 3)")
    p.add_argument("--kind", nargs="+", choices=("headless", "browser"), default=["headless"],
                   help="client kinds (default headless)")
    p.add_argument("--seconds", type=float, default=10.0, help="measured seconds per case (default 10)")
    p.add_argument("--warmup", type=float, default=3.0, help="seconds after the clients connect, not measured (default 3)")
    p.add_argument("--preload", type=int, default=0, metavar="N",
                   help="serve the first N frames from memory, decoded once, as a live camera's come (default: read "
                        "the source as serve does)")
    p.add_argument("--camera", action="store_true",
                   help="stream the frames (the first --preload N, default 300) live through a RealSense software "
                        "camera at the source's fps, and serve that camera as a device (needs pyrealsense2)")
    p.add_argument("--no-clients-baseline", action="store_true", help="skip the case with no client")
    p.add_argument("--json", dest="json_out", help="write the figures here")


def run(args: argparse.Namespace) -> int:
    from hpt4m_app.serving_load import CameraFeed, PreloadedSource, bench_serving
    from hpt4m.sources import open_source

    cfg = config_from_args(args)
    uri = args.source or cfg.server.source
    cases = [] if args.no_clients_baseline else [(0, "headless")]
    cases += [(n, k) for k in args.kind for n in args.clients]
    out = []
    for n, kind in cases:
        src = open_source(uri, **source_options(args))
        feed = None
        if args.camera:
            src = PreloadedSource(src, args.preload or 300)
            feed = CameraFeed(src.frames, src.fps)
        elif args.preload > 0:
            src = PreloadedSource(src, args.preload)
        fig = bench_serving(cfg, src, clients=n, kind=kind, seconds=args.seconds, warmup=args.warmup, feed=feed)
        print(f"{uri}: {fig.line()}", flush=True)
        out.append(fig.to_dict())
        if args.json_out:  # after every case: a long run that fails later keeps what it measured
            Path(args.json_out).parent.mkdir(parents=True, exist_ok=True)
            Path(args.json_out).write_text(json.dumps({"source": uri, "cases": out}, indent=2) + "\n")
    return 0
