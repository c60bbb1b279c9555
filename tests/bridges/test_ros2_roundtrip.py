"""The wire format, proof 2: a second process with its own DDS participant (ros2_camera_node.py) publishes a
synthetic recording's frames as ROS 2 Image / CameraInfo / tf; HPT4M consumes them through the `ros2:` source and
publishes through the ROS 2 bridge; that process subscribes to HPT4M's /tf and /hpt4m/head_pose: the head poses
in the camera frame (/tf camera -> head) equal `hpt4m process`'s frames.csv on the same frames, and those in the
world (/hpt4m/head_pose) the engine's run on them read directly. All traffic stays on the loopback interface
(tests/data/cyclonedds-lo.xml)."""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hpt4m.geometry import quat_to_R, rotation_angle
from hpt4m_app.bridges.ros2 import Ros2Bridge
from hpt4m_app.session import Session
from hpt4m_app.settings import load_app_config

HERE = Path(__file__).parent
LOOPBACK = HERE.parent / "data" / "cyclonedds-lo.xml"
SOURCE, FRAMES, W, H = "synthetic:two-balls", 24, 640, 480


@pytest.fixture
def loopback_dds(monkeypatch):
    monkeypatch.setenv("CYCLONEDDS_URI", LOOPBACK.resolve().as_uri())
    return LOOPBACK


def app_config(domain: int):
    cfg = load_app_config()
    cfg.server.tracker_process = False
    cfg.thermal.pose = "tracked"  # frames off the wire carry no simulator truth: both runs track
    cfg.server.ros2.domain_id = domain
    return cfg


def reference_poses() -> dict:
    """T_world_head per frame time, from the engine on the frames read directly."""
    from hpt4m.sources import open_source

    cfg = app_config(0)
    out = {}
    with Session(cfg, open_source(SOURCE, width=W, height=H), loop=False) as s:
        for latest in s.play(FRAMES):
            r = latest.result
            if r.pose is not None:
                out[round(float(latest.frame.timestamp), 4)] = np.asarray(r.T_world_camera) @ r.pose.T_camera_head
    return out


def process_poses(tmp_path: Path) -> dict:
    """frames.csv of `hpt4m process` on the same frames: timestamp -> (x, y, z, qw, qx, qy, qz) in the camera
    frame, for the tracked ones."""
    cfg = tmp_path / "process.yaml"
    cfg.write_text("server:\n  tracker_process: false\n")
    out = tmp_path / "process"
    subprocess.run([sys.executable, "-m", "hpt4m_app.cli", "--config", str(cfg), "process", SOURCE, "--frames",
                    str(FRAMES), "--pose", "tracked", "--out", str(out)], check=True, cwd=tmp_path)
    with open(out / "frames.csv", newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["tracked"] == "1"]
    return {round(float(r["timestamp"]), 4): [float(r[k]) for k in ("x", "y", "z", "qw", "qx", "qy", "qz")]
            for r in rows}


@pytest.mark.slow
def test_two_process_round_trip(loopback_dds, tmp_path):
    domain = 87
    out = tmp_path / "node.json"
    env = dict(os.environ, CYCLONEDDS_URI=loopback_dds.resolve().as_uri())
    node = subprocess.Popen([sys.executable, str(HERE / "ros2_camera_node.py"), str(domain), SOURCE, str(FRAMES),
                             str(out), str(W), str(H)], env=env)
    try:
        cfg = app_config(domain)
        session = Session(cfg, f"ros2:{domain}", loop=False, source_options={"timeout": 60.0})
        session.open()
        assert session.source.kind == "ros2" and session.source.intrinsics.width == W
        bridge = Ros2Bridge(cfg.server.ros2)
        bridge.start(session)
        try:
            played = sum(1 for _ in session.play(FRAMES))
        finally:
            bridge.close()
            session.stop()
        assert node.wait(timeout=120) == 0
    finally:
        if node.poll() is None:
            node.kill()
    got = json.loads(out.read_text())
    assert played == FRAMES and len(got["sent"]) == FRAMES
    base = 1_766_000_000.0
    # every frame's world -> camera transform came back on /tf, with the frame's own stamp
    assert sorted(round(float(k) - base, 3) for k in got["tf"] if got["tf"][k][0] == "hpt4m_camera") == \
        sorted(round(s - base, 3) for s in got["sent"])
    # the head in the camera frame, /tf camera -> head, against process's frames.csv (5 decimals)
    heads = {round(float(k) - base, 4): v for k, v in got["head_tf"].items()}
    want = process_poses(tmp_path)
    assert len(want) >= FRAMES // 2 and sorted(heads) == sorted(want)
    for t, (x, y, z, qw, qx, qy, qz) in want.items():
        _child, hx, hy, hz, hqx, hqy, hqz, hqw = heads[t]
        assert np.allclose([hx, hy, hz], [x, y, z], atol=2e-5), t
        assert np.degrees(rotation_angle(quat_to_R(np.array([hqw, hqx, hqy, hqz])), quat_to_R(np.array([qw, qx, qy, qz])))) < 0.01, t
    # the head in the world, /hpt4m/head_pose, against the engine on the frames read directly
    ref = reference_poses()
    assert len(ref) >= FRAMES // 2, "the reference run tracked too few frames to compare"
    poses = {round(float(k) - base, 4): v for k, v in got["poses"].items()}
    assert sorted(poses) == sorted(ref), "head poses for other frames than the direct run"
    for t, T_ref in ref.items():
        x, y, z, qx, qy, qz, qw = poses[t]
        assert np.allclose([x, y, z], T_ref[:3, 3], atol=1e-3), t
        assert np.degrees(rotation_angle(quat_to_R(np.array([qw, qx, qy, qz])), T_ref[:3, :3])) < 0.1, t
    print(f"latency head_pose median {np.median(got['latency_ms']):.1f} ms over {len(got['latency_ms'])}; "
          f"resent {got['resent']}")
