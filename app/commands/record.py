"""Record a frame source to an HPT4M recording folder (or an MCAP ROS2 bag) as the frames come."""

from __future__ import annotations

import sys

from hpt4m.errors import HPT4MError
from hpt4m.sources import open_source

from .common import add_source_arguments, config_from_args, source_options
from .progress import Progress

HELP = "record a source to a folder (hpt4m format) or a ROS2 bag"


def add_arguments(p) -> None:
    add_source_arguments(p)
    p.add_argument("--out", required=True, help="output folder (must not hold a recording yet)")
    p.add_argument("--frames", type=int, default=None, help="stop after N frames (default: until the source ends or Ctrl-C)")
    p.add_argument("--format", choices=("hpt4m", "rosbag2"), default="hpt4m",
                   help="hpt4m: PNG colour + 16-bit PNG depth (mm) + meta.yaml + index.jsonl; rosbag2: MCAP ROS2 bag")


def run(args) -> int:
    from hpt4m.sources.recording import RecordingWriter
    from hpt4m.sources.rosbag import Rosbag2Writer

    cfg = config_from_args(args)
    with open_source(args.source, limits=cfg.source, **source_options(args)) as src:
        total = args.frames if args.frames is not None else src.frame_count
        progress = Progress(total, desc="record", verb="recorded")
        src.on_skip = lambda index, reason: progress.write(f"skipped frame {index}: {reason}")
        cls = RecordingWriter if args.format == "hpt4m" else Rosbag2Writer
        writer = cls(args.out, src.intrinsics, cfg, fps=src.fps, source=args.source, registered=src.registered)
        try:
            with writer:
                while args.frames is None or progress.n < args.frames:
                    frame = src.read()
                    if frame is None:
                        break
                    writer.write(frame)
                    progress.update()
        except KeyboardInterrupt:
            progress.close()
            print(f"interrupted: the recording is closed with {progress.n} frames", file=sys.stderr)
        except HPT4MError:
            progress.close()
            print(f"stopped by an error: the recording is closed with the {progress.n} frames before the fault",
                  file=sys.stderr)
            raise
        finally:
            progress.close()
    print(f"wrote {progress.n} frames to {args.out}"
          + (f" ({len(src.skipped)} corrupt frames skipped)" if src.skipped else ""), file=sys.stderr)
    return 0
