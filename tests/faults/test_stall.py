"""Fault matrix: a source that stalls (no frame for source.stall_after seconds) gets a status line, an alert event
and a notice; when frames return, the session says so and plays on with nothing lost."""

from __future__ import annotations

import threading
import time

from hpt4m.sources import open_source
from hpt4m.sources.base import FrameSource
from hpt4m_app.session import Session, SessionListener
from hpt4m_app.settings import load_app_config
from tests.fuzz import builders

STALL_AT = 3


class GatedRecording(FrameSource):
    """A real HPT4M recording whose frame STALL_AT waits for `gate`: a camera or file system that stops delivering
    (a USB hub resetting, an NFS server away) and later comes back."""

    kind = "gated-recording"

    def __init__(self, path) -> None:
        super().__init__()
        self.inner = open_source(path)
        self.intrinsics, self.fps, self.frame_count, self.uri = self.inner.intrinsics, self.inner.fps, \
            self.inner.frame_count, f"gated:{path}"
        self.gate = threading.Event()
        self.waiting = threading.Event()
        self.n = 0

    def _read(self):
        if self.n == STALL_AT and not self.gate.is_set():
            self.waiting.set()
            self.gate.wait(60)
        self.n += 1
        return self.inner.read()

    def _close(self) -> None:
        self.gate.set()
        self.inner.close()


class Notices(SessionListener):
    def __init__(self) -> None:
        self.titles: list[str] = []

    def notice(self, title, body, color, seconds) -> None:
        self.titles.append(title)


def wait_until(cond, timeout: float = 60.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if cond():
            return True
        time.sleep(0.02)
    return False


def texts(session: Session) -> list[str]:
    return [e.text for e in session.events.newest_first()]


def test_a_stalled_source_is_reported_and_resumes(tmp_path):
    rec = builders.write_recording(tmp_path / "rec", n=6)
    cfg = load_app_config(overrides={"source": {"stall_after": 0.5}, "server": {"tracker_process": False}})
    src = GatedRecording(rec)
    session = Session(cfg, src, loop=False)
    notices = Notices()
    session.listeners.append(notices)
    session.start()
    try:
        assert wait_until(lambda: session.stalled is not None), texts(session)
        assert src.waiting.is_set() and session.frames_processed == STALL_AT  # every frame before the stall played
        assert "source stalled: no frame from gated:" in session.stalled
        assert any(t.startswith("source stalled") for t in texts(session)) and "Source stalled" in notices.titles
        src.gate.set()
        assert wait_until(session.finished.is_set), texts(session)
        assert session.stalled is None and session.frames_processed == 6
        resumed = [t for t in texts(session) if t.startswith("source resumed after")]
        assert len(resumed) == 1 and "Source resumed" in notices.titles
    finally:
        session.stop()
