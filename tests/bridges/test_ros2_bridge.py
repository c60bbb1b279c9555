"""The ROS 2 bridge on a real session and real DDS participants (loopback only): what a ROS 2 subscriber receives
on each topic, and a stalled subscriber (its history full, never read) that costs dropped messages, counted and
told on /hpt4m/events, while the engine plays every frame."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pytest
from cyclonedds.qos import Policy, Qos
from cyclonedds.sub import DataReader

from hpt4m.ros2 import msgs as M
from hpt4m.ros2.dds import Participant
from hpt4m.sources import open_source
from hpt4m_app.bridges.ros2 import Ros2Bridge
from hpt4m_app.session import Session
from hpt4m_app.settings import load_app_config

FRAMES = 40


@pytest.fixture(autouse=True)
def loopback_dds(monkeypatch):
    monkeypatch.setenv("CYCLONEDDS_URI", (Path(__file__).parents[1] / "data" / "cyclonedds-lo.xml").resolve().as_uri())


def take_all(reader, msg_type, into: list) -> None:
    into.extend(m for m in reader.take(100) if isinstance(m, msg_type))


def test_topics_and_a_stalled_subscriber():
    cfg = load_app_config()
    cfg.server.tracker_process = False
    cfg.thermal.pose = "truth"  # the simulator's head pose on every frame (at 320x240 the helmet is not tracked)
    cfg.server.ros2.domain_id = 94
    session = Session(cfg, open_source("synthetic:two-balls", width=320, height=240), loop=False)
    session.open()
    bridge = Ros2Bridge(cfg.server.ros2)
    bridge.start(session)
    sub = Participant(94)
    types = {"/tf": M.TFMessage, "/hpt4m/head_pose": M.PoseStamped, "/hpt4m/thermal": M.PointCloud2,
             "/hpt4m/ooi": M.MarkerArray, "/hpt4m/events": M.String}
    readers = {t: sub.reader(t, ty, depth=1000) for t, ty in types.items()}
    static = sub.reader("/tf_static", M.TFMessage, transient_local=True, depth=1)
    # the stalled one: keeps all, room for one sample, never reads: the reliable writer cannot deliver to it
    full = Qos(Policy.Reliability.Reliable(max_blocking_time=0), Policy.History.KeepAll,
               Policy.ResourceLimits(max_samples=1, max_instances=1, max_samples_per_instance=1))
    stalled = DataReader(sub.dp, sub.topic("/hpt4m/thermal", M.PointCloud2), qos=full)
    got = {t: [] for t in types}
    deadline = time.monotonic() + 10
    while not all(len(w.get_matched_subscriptions()) >= 1 for w in bridge.writers.values()) and time.monotonic() < deadline:
        time.sleep(0.05)
    try:
        played = 0
        for _latest in session.play(FRAMES):
            played += 1
            for t, r in readers.items():
                take_all(r, types[t], got[t])
        end = time.monotonic() + 3.0
        while time.monotonic() < end and bridge.published_frames + bridge.superseded < FRAMES:
            time.sleep(0.05)
        time.sleep(1.5)  # the bridge tells drops at most once a second
        for t, r in readers.items():
            take_all(r, types[t], got[t])
        statics = [m for m in static.take(5) if isinstance(m, M.TFMessage)]
        status = bridge.status()
    finally:
        bridge.close()
        session.stop()
        del stalled
        sub.close()

    assert played == FRAMES
    assert bridge.published_frames + bridge.superseded == FRAMES
    # /tf: world -> camera every frame, camera -> head where tracked; head_pose where tracked
    tf_frames = [m for m in got["/tf"]]
    assert len(tf_frames) == bridge.published_frames
    assert all(m.transforms[0].header.frame_id == "world" and m.transforms[0].child_frame_id == "hpt4m_camera"
               for m in tf_frames)
    heads = [m for m in tf_frames if len(m.transforms) == 2]
    assert heads and all(m.transforms[1].child_frame_id == "hpt4m_head" for m in heads)
    assert len(got["/hpt4m/head_pose"]) == len(heads)
    assert statics and statics[0].transforms[0].child_frame_id == "hpt4m_camera_link"
    # /hpt4m/thermal: x y z heat rgb, 20 bytes a point
    assert got["/hpt4m/thermal"], "the healthy subscriber got no thermal map"
    cloud = got["/hpt4m/thermal"][-1]
    assert [f.name for f in cloud.fields] == ["x", "y", "z", "heat", "rgb"] and cloud.point_step == 20
    pts = np.frombuffer(bytes(cloud.data), dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("heat", "<f4"),
                                                  ("rgb", "<u4")])
    assert cloud.width > 0 and len(pts) == cloud.width and np.all((pts["heat"] > 0) & (pts["heat"] <= 1))
    # /hpt4m/ooi: a DELETEALL, then cubes and labels
    assert got["/hpt4m/ooi"] and all(a.markers[0].action == M.MarkerConst.DELETEALL for a in got["/hpt4m/ooi"])
    # the stalled subscriber cost dropped thermal messages, counted and told to the others
    assert bridge.dropped["/hpt4m/thermal"] > 0 and "messages dropped" in status
    events = [json.loads(m.data) for m in got["/hpt4m/events"]]
    told = [e for e in events if e["type"] == "dropped"]
    assert told and told[-1]["per_topic"]["/hpt4m/thermal"] > 0
    assert all(e["type"] in ("type_found", "discovery", "alert", "dropped") for e in events)
