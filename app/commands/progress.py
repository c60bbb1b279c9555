"""The verbs' progress on stderr: tqdm's bar on a terminal, plain lines in a log, a pipe or CI.

A carriage-return bar written into a pipe joins hundreds of updates into one line (record's 600 frames made one
30 kB line), so where the stream is not a terminal a Progress prints a whole line every `every` items and a last
one with the final count instead. process, record, bench and eval thermal all draw theirs with it.
"""

from __future__ import annotations

import sys
import time
from typing import IO, Optional

LINES_PER_RUN = 10  # plain mode with a known total: about this many lines in a whole run
EVERY_UNKNOWN = 100  # plain mode without a total (a live camera): a line per this many items


class Progress:
    """update() per item, write() for a message on its own line, close() (or a with block) at the end.

    verb names what was done in a plain line ("recorded 120/600 frames  29.8 fps"); desc labels the tqdm bar."""

    def __init__(self, total: Optional[int], *, desc: str, verb: str, unit: str = "frame",
                 stream: Optional[IO[str]] = None, every: Optional[int] = None, bar: Optional[bool] = None) -> None:
        self.stream = stream if stream is not None else sys.stderr
        self.total = total or None
        self.verb, self.unit = verb, unit
        self.every = every or (max(1, -(-self.total // LINES_PER_RUN)) if self.total else EVERY_UNKNOWN)
        self.n, self._t0, self._shown = 0, time.monotonic(), 0
        self.bar = None
        if self.stream.isatty() if bar is None else bar:
            from tqdm import tqdm

            self.bar = tqdm(total=self.total, file=self.stream, unit=unit, desc=desc)

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def update(self, n: int = 1) -> None:
        self.n += n
        if self.bar is not None:
            self.bar.update(n)
        elif self.n - self._shown >= self.every or self.n == self.total:
            self._line()

    def _line(self) -> None:
        self._shown = self.n
        dt = time.monotonic() - self._t0
        rate = self.n / dt if dt > 0 else 0.0
        per_s = "fps" if self.unit == "frame" else f"{self.unit}s/s"
        print(f"{self.verb} {self.n}{'/' + str(self.total) if self.total else ''} {self.unit}s  {rate:.1f} {per_s}",
              file=self.stream, flush=True)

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
            self._line()
