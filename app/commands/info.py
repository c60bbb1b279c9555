"""Print what a frame source is: kind, frame count, resolution, fps, intrinsics."""

from __future__ import annotations

import json

from hpt4m.sources import open_source

from .common import add_source_arguments, source_options

HELP = "describe a frame source"


def add_arguments(p) -> None:
    add_source_arguments(p)
    p.add_argument("--json", action="store_true", help="print JSON instead of text")


def run(args) -> int:
    with open_source(args.source, **source_options(args)) as src:
        info = src.info()
    if args.json:
        print(json.dumps(info, indent=2))
        return 0
    for k, v in info.items():
        if isinstance(v, dict):
            v = "  ".join(f"{kk}={vv}" for kk, vv in v.items())
        print(f"{k:>13}: {v}")
    return 0
