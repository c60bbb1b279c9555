"""Record a frame source to an HPT4M recording folder (or an MCAP ROS2 bag) as the frames come."""

from __future__ import annotations

import sys
import time

from hpt4m.errors import HPT4MError
from hpt4m.sources import open_source

from .common import add_source_arguments, config_from_args, source_options

HELP = "record a source to a folder (hpt4m format) or a ROS2 bag"
LINE_EVERY_S = 2.0  # seconds between plain progress lines when stderr is not a terminal


class _Progress:
    """record's progress on stderr: on a terminal the tqdm bar the other verbs draw; in a log, a pipe or CI a plain
    line every LINE_EVERY_S seconds, since a carriage-return bar there joins hundreds of updates into one line."""

    def __init__(self, total, stream=None) -> None:
        self.stream = stream if stream is not None else sys.stderr
        self.total = total or None
        self.n, self._t0, self._last, self._shown = 0, time.monotonic(), None, 0
        self.bar = None
        if self.stream.isatty():
            from tqdm import tqdm

            self.bar = tqdm(total=self.total, file=self.stream, unit="frame", desc="record")

    def update(self) -> None:
        self.n += 1
        if self.bar is not None:
            self.bar.update()
            return
        now = time.monotonic()
        if self._last is None or now - self._last >= LINE_EVERY_S or self.n == self.total:
            self._line(now)

    def _line(self, now: float) -> None:
        self._last, self._shown = now, self.n
        dt = now - self._t0
        print(f"recorded {self.n}{'/' + str(self.total) if self.total else ''} frames  "
              f"{self.n / dt if dt > 0 else 0:.1f} fps", file=self.stream, flush=True)

    def write(self, text: str) -> None:
        """A message on its own line, without breaking the bar."""
        if self.bar is not None:
            self.bar.write(text, file=self.stream)
        else:
            print(text, file=self.stream, flush=True)

    def close(self) -> None:
        """End the bar; in plain mode, a last line with the final count when the latest one is older."""
        if self.bar is not None:
            self.bar.close()
            self.bar = None
        elif self.n != self._shown:
            self._line(time.monotonic())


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
    with open_source(args.source, **source_options(args)) as src:
        total = args.frames if args.frames is not None else src.frame_count
        progress = _Progress(total)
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
            print(f"the source failed: the recording is closed with the {progress.n} frames before the fault",
                  file=sys.stderr)
            raise
        finally:
            progress.close()
    print(f"wrote {progress.n} frames to {args.out}"
          + (f" ({len(src.skipped)} corrupt frames skipped)" if src.skipped else ""), file=sys.stderr)
    return 0
