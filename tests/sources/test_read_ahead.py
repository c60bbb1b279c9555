"""FrameSource.read_ahead: a worker thread reads the next frames while the consumer works, and the consumer sees
exactly what a plain read gives: the same frames in the same order, skips reported in frame order (and only those
of frames it reached), the end, seeks and errors."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from hpt4m.errors import SourceError
from hpt4m.sources import open_source
from hpt4m.sources.base import FrameSource
from hpt4m.types import Frame, Intrinsics

from .conftest import write_tum
from .test_skip_reports import _truncate


def _frames(src, n=None):
    out = []
    while n is None or len(out) < n:
        f = src.read()
        if f is None:
            break
        out.append(f)
    return out


def test_read_ahead_gives_the_frames_a_plain_read_gives(tmp_path):
    tum = write_tum(tmp_path / "tum", n=12)
    with open_source(tum) as plain:
        expected = _frames(plain)
    with open_source(tum) as src:
        src.read_ahead = 3
        got = _frames(src)
        assert src.read() is None and src.read() is None  # the end stays the end
        src.seek(5)  # a seek after the end starts again
        again = _frames(src, 2)
    assert [f.index for f in got] == [f.index for f in expected] == list(range(12))
    for a, b in zip(got, expected):
        assert a.timestamp == b.timestamp
        np.testing.assert_array_equal(a.color, b.color)
        np.testing.assert_array_equal(a.depth, b.depth)
    assert [f.index for f in again] == [5, 6]


def test_skips_are_reported_when_the_consumer_reaches_them(tmp_path):
    tum = write_tum(tmp_path / "tum", n=10)
    _truncate(sorted((tum / "rgb").iterdir())[2])
    _truncate(sorted((tum / "rgb").iterdir())[8])
    seen = []
    with open_source(tum) as src:
        src.read_ahead = 4
        src.on_skip = lambda i, why: seen.append((i, threading.current_thread() is threading.main_thread()))
        first = _frames(src, 4)  # frames 0, 1, 3, 4: the worker has read past frame 8 by now, or soon will
        assert [f.index for f in first] == [0, 1, 3, 4]
        assert seen == [(2, True)] and [i for i, _ in src.skipped] == [2]  # not 8: the consumer is not there yet
        rest = _frames(src)
    assert [f.index for f in rest] == [5, 6, 7, 9]
    assert seen == [(2, True), (8, True)]  # on the consumer's thread, in order


def test_seek_mid_stream_drops_what_was_read_ahead(tmp_path):
    tum = write_tum(tmp_path / "tum", n=20)
    with open_source(tum) as src:
        src.read_ahead = 4
        assert [f.index for f in _frames(src, 3)] == [0, 1, 2]
        src.seek(15)
        assert [f.index for f in _frames(src, 2)] == [15, 16]
        src.seek(1)
        assert [f.index for f in _frames(src)] == list(range(1, 20))


class _FailingSource(FrameSource):
    """Frames 0..4; reading frame 2 fails once with a SourceError (a bag chunk that cannot be read)."""

    kind = "test"

    def __init__(self) -> None:
        super().__init__()
        self.intrinsics = Intrinsics(8, 6, 5.0, 5.0, 3.5, 2.5)
        self._next, self.failed, self.closed = 0, False, False

    def _read(self):
        if self.closed:
            raise AssertionError("read after close")
        i = self._next
        if i >= 5:
            return None
        if i == 2 and not self.failed:
            self.failed = True
            raise SourceError("chunk 2 unreadable")
        self._next += 1
        return Frame(color=np.zeros((6, 8, 3), np.uint8), depth=np.ones((6, 8), np.float32), intrinsics=self.intrinsics,
                     timestamp=i / 30, index=i)

    def _close(self) -> None:
        self.closed = True


def test_an_error_reaches_the_consumer_in_order_and_reading_goes_on():
    src = _FailingSource()
    src.read_ahead = 3
    assert [f.index for f in _frames(src, 2)] == [0, 1]
    with pytest.raises(SourceError, match="chunk 2"):
        src.read()
    assert [f.index for f in _frames(src)] == [2, 3, 4]
    src.close()


def test_close_stops_the_worker_before_the_source_closes():
    src = _FailingSource()
    src.failed = True
    src.read_ahead = 2
    assert src.read().index == 0
    src.close()  # the worker may be inside _read(): close waits for it, so _read never runs on a closed source
    assert src.closed and not any(t.name == "hpt4m-read-ahead" for t in threading.enumerate())


def test_a_live_source_is_read_ahead_by_at_most_two_frames():
    """A device's frames are taken off it (and prepared: the head tracked) on the worker, but never more than
    LIVE_READ_AHEAD ahead: further behind, the device's own buffer drops frames, as it would unread."""
    import time

    from hpt4m.sources.base import LIVE_READ_AHEAD

    src = _FailingSource()
    src.failed, src.is_live, src.read_ahead = True, True, 4
    prepared = []
    src.prepare = lambda f: prepared.append((f.index, threading.current_thread() is threading.main_thread()))
    assert src.read().index == 0
    full = 1 + LIVE_READ_AHEAD + 1  # the frame taken, the queue, and one more in the worker's hand
    deadline = time.monotonic() + 10.0
    while src._next < full and time.monotonic() < deadline:  # however loaded the machine, let it fill up
        time.sleep(0.01)
    time.sleep(0.3)  # then give it time to read further, were it not bounded
    assert src._next == full  # a file source would have read all 5 by now (read_ahead 4)
    assert [f.index for f in _frames(src)] == [1, 2, 3, 4]
    assert prepared == [(i, False) for i in range(5)]  # every frame, in order, on the worker
    src.close()
