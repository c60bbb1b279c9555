"""examples/robot_listener.py, a lab's own listener (plain cyclonedds, another process), against a session run to
its subject-left alert through the ROS 2 bridge: it prints the objects left undiscovered where the alert puts them,
in the world frame and, through /tf, in the camera's frame."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hpt4m.geometry import invert_T
from hpt4m.sources import open_source
from hpt4m_app.bridges.ros2 import Ros2Bridge
from hpt4m_app.session import Session
from hpt4m_app.settings import load_app_config

REPO = Path(__file__).resolve().parents[2]
LOOPBACK = REPO / "tests" / "data" / "cyclonedds-lo.xml"
NUM = r"(-?\d+\.\d+)"


@pytest.mark.slow
def test_robot_listener_prints_the_undiscovered_at_the_alert(monkeypatch):
    monkeypatch.setenv("CYCLONEDDS_URI", LOOPBACK.as_uri())
    env = dict(os.environ, CYCLONEDDS_URI=LOOPBACK.as_uri())
    listener = subprocess.Popen([sys.executable, str(REPO / "examples" / "robot_listener.py"), "--domain", "95",
                                 "--frame", "hpt4m_camera", "--timeout", "600"], env=env, stdout=subprocess.PIPE,
                                text=True)
    try:
        assert "listening on DDS domain 95" in listener.stdout.readline()
        cfg = load_app_config()
        cfg.server.tracker_process = False
        cfg.server.ros2.domain_id = 95
        session = Session(cfg, open_source("synthetic:search-room", width=320, height=240), loop=False)
        session.open()
        bridge = Ros2Bridge(cfg.server.ros2)
        bridge.start(session)
        alert, T_world_camera = None, None
        try:
            for latest in session.play():
                r = latest.result
                if r.ooi is not None and any(e.event == "subject_lost" for e in r.ooi.events):
                    alert = next(e for e in r.ooi.events if e.event == "subject_lost")
                    T_world_camera = np.asarray(r.T_world_camera)
                    break
            out, _ = listener.communicate(timeout=60)
        finally:
            bridge.close()
            session.stop()
    finally:
        if listener.poll() is None:
            listener.kill()
    assert alert is not None and alert.undiscovered, "search-room raised no alert with objects left undiscovered"
    assert listener.returncode == 0, out
    print(out)  # what a lab's operator reads (docs/bridges.md shows it)
    assert f"ALERT: subject lost for {alert.lost_s:.1f} s" in out
    lines = [ln for ln in out.splitlines() if ln.strip().startswith("undiscovered ")]
    assert len(lines) == len(alert.undiscovered)
    T_camera_world = invert_T(T_world_camera)
    for info, line in zip(alert.undiscovered, lines):
        m = re.search(rf"{info.cls} #{info.number}: \({NUM}, {NUM}, {NUM}\) m in world.*\({NUM}, {NUM}, {NUM}\) m in "
                      r"hpt4m_camera", line)
        assert m, line
        world, cam = np.array(m.groups()[:3], float), np.array(m.groups()[3:], float)
        assert np.allclose(world, info.position, atol=1e-3)
        # the camera is fixed in search-room: /tf's world -> camera places the object where the engine's pose does
        assert np.allclose(cam, T_camera_world[:3, :3] @ np.asarray(info.position) + T_camera_world[:3, 3], atol=2e-3)
        assert "from the subject's last head position" in line
