"""A RealSense recording (.db3 or .bag) played by the SDK's playback, frame by frame, seekable.

Not by sources/rosbag.py: `rosbags` cannot open a lone .db3 without its metadata.yaml, and the SDK stores images
compressed and depth units as an option. One pass at open counts and indexes the frames.
"""

from __future__ import annotations

from pathlib import Path
from typing import Optional

from ..errors import SourceError
from ..types import Frame
from .realsense_stream import RealSenseBase


class RealSenseRecording(RealSenseBase):
    """A RealSense recording (.db3 or .bag) played by the SDK, frame by frame (not real time); seekable."""

    seekable = True

    def __init__(self, path: Path, *, realtime: bool = False, timeout: float = 2.0) -> None:
        super().__init__()
        self._init_common(str(path))
        self.kind = "realsense-" + path.suffix.lower().lstrip(".")
        self.realtime = realtime
        self._path, self._timeout_ms = path, int(timeout * 1000)
        self._start()
        n = 0  # one pass to count the frames (the SDK knows the duration, not the frame count)
        while self._wait(self._playback) is not None:
            n += 1
        if n == 0:
            self.close()
            raise SourceError(f"{path}: the recording holds no frame with both depth and colour")
        self.frame_count = n
        self._rewind()

    def _start(self) -> None:
        """Load the file and stream it from its start, every frame (not real time: the playback waits for us)."""
        try:
            dev = self._rs.context().load_device(str(self._path))
        except RuntimeError as e:
            raise SourceError(f"{self._path}: not a RealSense recording the SDK can play ({e})") from None
        self._playback = dev.as_playback()
        self._playback.set_real_time(False)
        self._open_streams(dev, playback=self._playback)
        self._pos = 0

    def _rewind(self) -> None:
        """Back to the first frame: a fresh playback (frames the syncer holds would still come after a seek)."""
        self._close_streams()
        self._start()
        self._pace_t0 = None

    def _read(self) -> Optional[Frame]:
        while self._sensors and self._pos < (self.frame_count or 0):
            pair = self._wait(self._playback)
            if pair is None:
                break
            self._index = self._pos
            self._pos += 1
            f = self._frame(pair)
            if f is not None:
                return f
            self.skipped.append((self._index, "first frame came unpaired and needs aligning"))
        return None

    def _seek(self, index: int) -> None:
        """Frame `index`: rewind when it lies behind, then read forward to it (the SDK seeks by file time, and
        where a frame lies in the file is not its timestamp)."""
        if index < self._pos:
            self._rewind()
        while self._pos < index:
            if self._wait(self._playback) is None:
                raise SourceError(f"{self.uri}: playback ended before frame {index}")
            self._pos += 1

    def _close(self) -> None:
        self._close_streams()
