"""The FrameSource interface every input (device, file, simulator) implements."""

from __future__ import annotations

import logging
import queue
import threading
import time
from typing import Callable, Iterator, Optional

from ..errors import FrameError
from ..types import Frame, Intrinsics

log = logging.getLogger(__name__)

READ_AHEAD = 4  # frames that serve and process read ahead of the engine (FrameSource.read_ahead)
# a live device's frames wait at most this many for the engine: further behind, the device's own buffer drops
# frames, as it did before they were read ahead (its frames come when they come, read ahead or not)
LIVE_READ_AHEAD = 2


class FrameSource:
    """A stream of Frames. Subclasses set the attributes below in __init__ and implement _read().

    Finite sources (files, simulator scenes) know `frame_count` and may be `seekable`;
    live sources (devices) have frame_count None and `is_live` True.

    With `read_ahead` > 0 a worker thread reads the frames (and calls `prepare` on each) ahead of the consumer:
    a file's next frames are decoded, a device's next frame taken off the device and its head tracked, while
    the consumer works on the frame before (ReadAhead). A device is read at most LIVE_READ_AHEAD frames ahead.
    """

    kind: str = "?"  # short name of the source type, e.g. "tum", "oni", "synthetic"
    uri: str = ""
    intrinsics: Intrinsics
    fps: float = 30.0
    frame_count: Optional[int] = None
    is_live: bool = False
    seekable: bool = False
    registered: bool = True  # depth is registered to colour
    has_truth: bool = False  # frames carry simulator ground truth
    realtime: bool = False  # pace reads to the source's own clock (file playback)
    # called with (index, reason) for every frame the reader drops; None: the drop is logged as a warning
    on_skip: Optional[Callable[[int, str], None]] = None
    open_args: Optional[tuple[str, dict]] = None  # (uri, options) open_source was given: what reopen() opens again
    # frames read ahead on a worker thread (0: none; a device at most LIVE_READ_AHEAD); serve and process set it
    read_ahead: int = 0
    threaded_reads: bool = True  # False: the library must be read on the consumer's thread (never read ahead)
    # called with each frame on the read-ahead worker, in frame order, before the consumer gets it: work that
    # overlaps the consumer's on the frame before (the workbench tracks the head there: Engine.track_ahead)
    prepare: Optional[Callable[[Frame], None]] = None
    _ahead: Optional["ReadAhead"] = None
    _ahead_ended = False  # the read-ahead met the end: further reads return None until a seek

    def __init__(self) -> None:
        self._pace_t0: Optional[float] = None
        self._pace_ts0: float = 0.0
        self.skipped: list[tuple[int, str]] = []  # (index, reason) of corrupt frames skipped

    def report_skip(self, index: int, reason: str) -> None:
        """Record a dropped frame (corrupt, truncated, missing depth) in `skipped` and tell `on_skip`.

        Every reader calls this for each frame it passes over, so `process`, `record` and the workbench
        report every one (progress output, summary.json's frames_skipped, the events log).
        """
        if self._ahead is not None and self._ahead.on_worker():
            self._ahead.defer_skip(index, reason)  # reported when the consumer reaches it, in frame order
            return
        self.skipped.append((int(index), str(reason)))
        if self.on_skip is not None:
            self.on_skip(int(index), str(reason))
        else:
            log.warning("%s: skipping frame %d: %s", self.uri, index, reason)

    # --- to implement
    def _read(self) -> Optional[Frame]:
        """Next frame, or None at the end of the stream."""
        raise NotImplementedError

    def _seek(self, index: int) -> None:
        raise NotImplementedError(f"{self.kind} source cannot seek")

    # --- public API
    def read(self) -> Optional[Frame]:
        """Next frame (None at the end). With `realtime`, waits until the frame's timestamp is due."""
        frame = self._next_frame()
        if frame is not None and self.realtime and not self.is_live:
            now = time.monotonic()
            if self._pace_t0 is None:
                self._pace_t0, self._pace_ts0 = now, frame.timestamp
            wait = (frame.timestamp - self._pace_ts0) - (now - self._pace_t0)
            if wait > 0:
                time.sleep(min(wait, 1.0))
        return frame

    def seek(self, index: int) -> None:
        """Make the next read() return frame `index` (0-based)."""
        if not self.seekable:
            raise NotImplementedError(f"{self.kind} source cannot seek")
        if self.frame_count is not None and not 0 <= index < self.frame_count:
            from ..errors import SourceError

            raise SourceError(f"{self.uri}: frame {index} out of range 0..{self.frame_count - 1}")
        self._pace_t0 = None
        self._stop_read_ahead()
        self._ahead_ended = False
        self._seek(index)

    def wait_frame(self, timeout: float) -> bool:
        """True once read() would return without blocking (a frame, the end or an error is ready), waiting up to
        `timeout` s; False when the source has given nothing in that time (a stalled device or file system).
        Only a source read ahead can tell: one read on the caller's thread answers True at once."""
        if self.read_ahead <= 0 or not self.threaded_reads:
            return True
        if self._ahead is None:
            if self._ahead_ended:
                return True
            self._start_read_ahead()
        return self._ahead.poll(timeout)

    def _start_read_ahead(self) -> None:
        depth = min(self.read_ahead, LIVE_READ_AHEAD) if self.is_live else self.read_ahead
        self._ahead = ReadAhead(self._read_prepared, depth)
        self._ahead.start()  # once self._ahead is set: report_skip asks it whose thread is calling

    def _next_frame(self) -> Optional[Frame]:
        if self.read_ahead <= 0 or not self.threaded_reads:
            return self._read()
        if self._ahead is None:
            if self._ahead_ended:
                return None
            self._start_read_ahead()
        frame, skips, error = self._ahead.get()
        for index, reason in skips:
            self.report_skip(index, reason)
        if error is not None:
            self._stop_read_ahead()  # the next read starts a new worker from where this one failed
            raise error
        if frame is None:
            self._stop_read_ahead()
            self._ahead_ended = True
        return frame

    def _read_prepared(self) -> Optional[Frame]:
        frame = self._read()
        if frame is not None and self.prepare is not None:
            self.prepare(frame)
        return frame

    def _stop_read_ahead(self) -> None:
        if self._ahead is not None:
            self._ahead.stop()
            self._ahead = None

    @property
    def read_ahead_thread(self) -> Optional[threading.Thread]:
        """The worker reading ahead now (None when frames are read on the consumer's thread), for benchmarks that
        clock its CPU time."""
        ahead = self._ahead
        return ahead.thread if ahead is not None else None

    def close(self) -> None:
        """Release files and devices. Safe to call twice."""
        self._stop_read_ahead()  # before the files go: the worker may be inside _read()
        self._close()

    def _close(self) -> None:
        """What a subclass releases."""

    def reopen(self) -> "FrameSource":
        """A fresh source on the same input (a device unplugged and plugged back), with the same `on_skip`.

        Raises SourceError while the device is still away. Works for every source open_source made (it opens
        the same URI and options again); close this one first, since a device may allow one handle at a time.
        """
        from ..errors import SourceError

        if self.open_args is None:
            raise SourceError(f"{self.uri}: this source was not opened by open_source, so it cannot reopen")
        from . import open_source

        uri, options = self.open_args
        src = open_source(uri, **options)
        src.on_skip = self.on_skip
        return src

    def info(self) -> dict:
        """What `hpt4m info` prints."""
        i = self.intrinsics
        return {
            "kind": self.kind,
            "uri": self.uri,
            "frames": self.frame_count if self.frame_count is not None else "live",
            "resolution": f"{i.width}x{i.height}",
            "fps": round(float(self.fps), 3),
            "intrinsics": {k: round(v, 3) if isinstance(v, float) else v for k, v in i.to_dict().items()},
            "registered": self.registered,
            "seekable": self.seekable,
            "ground_truth": self.has_truth,
        }

    def __iter__(self) -> Iterator[Frame]:
        while True:
            f = self.read()
            if f is None:
                return
            yield f

    def __enter__(self) -> "FrameSource":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class ReadAhead:
    """Calls a source's _read() (and its prepare) on a worker thread, up to `depth` frames ahead of the consumer.

    Decoding a recording's PNG pair takes about 16-25 ms of CPU at 640x480, a device's frame waits on the device,
    and tracking the head (in a process of its own) takes 6-10 ms; OpenCV's decoder, the simulator's ray casting
    and those waits release the GIL: read ahead, they run on the other core while the engine works on the frame
    before. Frames, the end (None), errors and the frames skipped on the way reach the consumer
    in order; the worker is the only caller of _read() until stop() returns, so sources need not be thread-safe.
    """

    def __init__(self, read: Callable[[], Optional[Frame]], depth: int) -> None:
        self._queue: queue.Queue = queue.Queue(maxsize=max(1, depth))
        self._stopping = threading.Event()
        self._skips: list[tuple[int, str]] = []  # skipped while reading the next frame (worker thread only)
        self._polled: Optional[tuple] = None  # the item poll() took off the queue, for the next get()
        self._thread = threading.Thread(target=self._work, args=(read,), name="hpt4m-read-ahead", daemon=True)

    def start(self) -> None:
        self._thread.start()

    @property
    def thread(self) -> threading.Thread:
        return self._thread

    def on_worker(self) -> bool:
        return threading.current_thread() is self._thread

    def defer_skip(self, index: int, reason: str) -> None:
        self._skips.append((index, reason))

    def _work(self, read: Callable[[], Optional[Frame]]) -> None:
        while not self._stopping.is_set():
            try:
                frame, error = read(), None
            except BaseException as e:  # handed to the consumer, which raises it
                frame, error = None, e
            item, self._skips = (frame, self._skips, error), []
            while not self._stopping.is_set():
                try:
                    self._queue.put(item, timeout=0.05)
                    break
                except queue.Full:
                    continue
            if frame is None:  # the end, or an error: the worker's job is done
                return

    def poll(self, timeout: float) -> bool:
        """True when the next get() will not block, waiting up to `timeout` s for the worker (consumer only)."""
        if self._polled is None:
            try:
                self._polled = self._queue.get(timeout=timeout)
            except queue.Empty:
                return False
        return True

    def get(self) -> tuple[Optional[Frame], list[tuple[int, str]], Optional[BaseException]]:
        """The next (frame or None, frames skipped before it, error or None)."""
        if self._polled is not None:
            item, self._polled = self._polled, None
            return item
        return self._queue.get()

    def stop(self) -> None:
        """Stop the worker and drop what it read ahead; returns once it is out of _read()."""
        self._stopping.set()
        self._thread.join()


class IndexedFrameSource(FrameSource):
    """A finite, seekable source whose frame i can be loaded on its own (files, bags, recordings).

    Subclasses set frame_count and implement load(i); a frame that fails to load with one of
    `skip_errors` is recorded in `skipped`, logged, and passed over instead of ending the stream.
    """

    seekable = True
    skip_errors: tuple[type[BaseException], ...] = (FrameError,)

    def __init__(self) -> None:
        super().__init__()
        self._pos = 0

    def load(self, i: int) -> Frame:
        """Frame `i`; raises FrameError (or another of skip_errors) when it is unusable."""
        raise NotImplementedError

    def _read(self) -> Optional[Frame]:
        while self._pos < (self.frame_count or 0):
            i = self._pos
            self._pos += 1
            try:
                return self.load(i)
            except self.skip_errors as e:
                self.report_skip(i, str(e))
        return None

    def _seek(self, index: int) -> None:
        self._pos = index
