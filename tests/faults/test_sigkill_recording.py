"""Fault matrix: `serve` killed with SIGKILL while it records (a power cut, the OOM killer). The recording opens
afterwards and plays to its last whole frame: each frame's index line is its commit point (sources/recording.py)."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time

import numpy as np
import pytest

from hpt4m.sources import open_source
from tests.faults.viser_wire import RawViserClient
from tests.fuzz import builders
from tests.helpers import make_frame_arrays
from tests.paths import REPO


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def connect(port: int, proc: subprocess.Popen, timeout: float = 120.0) -> RawViserClient:
    deadline = time.monotonic() + timeout
    while True:
        try:
            return RawViserClient(port)
        except OSError:
            if proc.poll() is not None or time.monotonic() > deadline:
                raise AssertionError(f"serve did not come up (exit {proc.poll()})") from None
            time.sleep(0.3)


def index_lines(folder) -> int:
    p = folder / "index.jsonl"
    return p.read_text().count("\n") if p.exists() else 0


@pytest.mark.timeout(300)
def test_serve_killed_while_recording_leaves_a_playable_recording(tmp_path):
    src = builders.write_recording(tmp_path / "src", n=30)  # played in a loop by serve
    recs = tmp_path / "recs"
    cfg = tmp_path / "cfg.yaml"
    cfg.write_text(f"server:\n  recordings_dir: {recs}\n  tracker_process: false\n")
    port = free_port()
    proc = subprocess.Popen([sys.executable, "-m", "hpt4m_app.cli", "--config", str(cfg), "serve", str(src),
                             "--port", str(port)], cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        with connect(port, proc) as client:  # the first client on loopback controls
            client.wait_for_control("Start recording")
            client.send_update("Start recording", True)
            deadline = time.monotonic() + 120
            while not (recs.is_dir() and any(index_lines(d) >= 20 for d in recs.iterdir())):
                assert time.monotonic() < deadline and proc.poll() is None, "serve recorded nothing"
                client.pump(0.2)
            os.kill(proc.pid, signal.SIGKILL)  # mid-recording: no close, no flush of anything unwritten
            proc.wait(30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(30)
    assert proc.returncode == -signal.SIGKILL
    (rec,) = list(recs.iterdir())
    whole = index_lines(rec)
    with open_source(rec) as r:
        frames = list(r)
    assert len(frames) >= 20 and len(frames) == whole and r.skipped == []
    start = int(frames[0].color[0, 0, 0]) // 10  # the source frame the recording started at (red = 10 * i)
    for k, f in enumerate(frames):  # the looping source's frames in order, pixel for pixel
        c, d = make_frame_arrays((start + k) % 30)
        assert np.array_equal(f.color, c) and np.allclose(f.depth, d, atol=5e-4)
