"""`hpt4m serve --ros2` end to end: the verb's own process publishes on the configured DDS domain (server.ros2,
loopback only), a subscriber here receives /tf and /hpt4m/thermal from it, and Ctrl-C stops it cleanly."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hpt4m.ros2 import msgs as M
from hpt4m.ros2.dds import Participant
from tests.helpers import stop_serve

REPO = Path(__file__).resolve().parents[2]
LOOPBACK = REPO / "tests" / "data" / "cyclonedds-lo.xml"


@pytest.mark.slow
def test_serve_ros2_publishes_and_stops_cleanly(tmp_path, monkeypatch):
    monkeypatch.setenv("CYCLONEDDS_URI", LOOPBACK.as_uri())
    cfg = tmp_path / "cfg.yaml"
    cfg.write_text("server:\n  tracker_process: false\n  ros2:\n    domain_id: 96\n")
    env = dict(os.environ, CYCLONEDDS_URI=LOOPBACK.as_uri())
    sub = Participant(96)
    tf = sub.reader("/tf", M.TFMessage, depth=100)
    thermal = sub.reader("/hpt4m/thermal", M.PointCloud2, depth=10)
    proc = subprocess.Popen([sys.executable, "-m", "hpt4m_app.cli", "--config", str(cfg), "serve", "synthetic:two-balls",
                             "--port", "0", "--ros2"], env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, cwd=tmp_path)
    got_tf, got_thermal = [], []
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not (len(got_tf) >= 10 and got_thermal):
            got_tf += [m for m in tf.take(100) if isinstance(m, M.TFMessage)]
            got_thermal += [m for m in thermal.take(10) if isinstance(m, M.PointCloud2)]
            time.sleep(0.05)
        out = stop_serve(proc)
    finally:
        if proc.poll() is None:
            proc.kill()
        sub.close()
    assert len(got_tf) >= 10 and got_thermal, out
    assert got_tf[-1].transforms[0].child_frame_id == "hpt4m_camera"
    assert "ROS 2 (DDS domain 96): 6 topics" in out and "hpt4m serve: stopping" in out
    final = out[out.index("hpt4m serve: stopping"):]
    assert re.search(r"ROS 2 \(DDS domain 96\): 6 topics, \d subscriber\(s\), \d+ frames published", final), final
    assert proc.returncode == 0, out
