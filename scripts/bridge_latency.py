#!/usr/bin/env python3
"""Latency and CPU of the bridges: from the engine's result to a message's arrival at a subscriber in another
process on this machine, measured with stamps, and the bridge's CPU per frame.

    .venv/bin/python scripts/bridge_latency.py ros2 [--source synthetic:search-room] [--width 640 --height 480]
                                               [--frames 300] [--domain 97] [--loopback]
    .venv/bin/python scripts/bridge_latency.py foxglove [--source ...] [--frames 300] [--port 8765] [--baseline]

ROS 2: the bridge sets each message's DDS source timestamp to the wall time the engine's result was ready
(Ros2Bridge.stepped); a subscriber process (this script with --subscriber) wakes on a WaitSet and takes each
message, and its arrival minus the source timestamp is the latency. The session runs as serve runs it: the engine
thread paced at the source's frame rate, the bridge's publisher thread beside it. CPU per frame: the publisher
thread's time plus stepped()'s on the engine thread, over the frames published. Prints one JSON object.

Foxglove: every message's header stamp and log time are the wall time the engine's result was handed to the
bridge (FoxgloveBridge.stepped); a client process (tests/bridges/foxglove_client.py, Foxglove's WebSocket protocol)
subscribed to every topic notes each message's arrival, minus its log time. CPU per frame: the sender thread's
time (the mapping, JPEG encoding, logging to the SDK) over the frames sent, and stepped()'s on the engine thread.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
LOOPBACK = REPO / "tests" / "data" / "cyclonedds-lo.xml"
ROS2_TOPICS = ("/tf", "/hpt4m/head_pose", "/hpt4m/thermal", "/hpt4m/ooi", "/hpt4m/events")


def play(session, n_frames: int) -> tuple[float, int]:
    """Start the session's engine thread and wait until it has stepped n_frames (or the source ended): (wall s,
    frames stepped)."""
    t0 = time.monotonic()
    session.start()
    while not session.finished.is_set() and session.frames_processed < n_frames:
        time.sleep(0.05)
    return time.monotonic() - t0, session.frames_processed


def ros2_subscriber(domain: int, out: str, seconds: float) -> None:
    """Take every message of HPT4M's topics as it arrives; write {topic: [latency ms, ...]} to `out`."""
    from cyclonedds.core import InstanceState, ReadCondition, SampleState, ViewState, WaitSet
    from cyclonedds.util import duration

    from hpt4m.ros2 import msgs as M
    from hpt4m.ros2.dds import Participant

    types = {"/tf": M.TFMessage, "/hpt4m/head_pose": M.PoseStamped, "/hpt4m/thermal": M.PointCloud2,
             "/hpt4m/ooi": M.MarkerArray, "/hpt4m/events": M.String}
    node = Participant(domain)
    readers = {t: node.reader(t, ty, depth=100) for t, ty in types.items()}
    ws = WaitSet(node.dp)
    for r in readers.values():
        ws.attach(ReadCondition(r, SampleState.Any | ViewState.Any | InstanceState.Any))
    lat: dict = {t: [] for t in types}
    print("ready", flush=True)
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        ws.wait(duration(milliseconds=200))
        for t, r in readers.items():
            for m in r.take(100):
                if isinstance(m, types[t]):
                    lat[t].append((time.time_ns() - m.sample_info.source_timestamp) / 1e6)
        if os.path.exists(out + ".stop"):
            break
    Path(out).write_text(json.dumps(lat))
    node.close()


def ros2_part(args) -> dict:
    import numpy as np

    from hpt4m.sources import open_source
    from hpt4m_app.bridges.ros2 import Ros2Bridge
    from hpt4m_app.session import Session
    from hpt4m_app.settings import load_app_config

    cfg = load_app_config(args.config)
    cfg.server.ros2.domain_id = args.domain
    if args.pose:
        cfg.thermal.pose = args.pose
    tmp = tempfile.mkdtemp(prefix="hpt4m-bridge-latency-")
    out = os.path.join(tmp, "ros2.json")
    sub = subprocess.Popen([sys.executable, __file__, "--subscriber", "--domain", str(args.domain), "--out", out,
                            "--seconds", "900"], stdout=subprocess.PIPE, text=True)
    assert sub.stdout.readline().strip() == "ready"
    src = open_source(args.source, width=args.width, height=args.height) if args.source.startswith("synthetic:") \
        else open_source(args.source)
    session = Session(cfg, src, loop=False)
    session.open()
    bridge = Ros2Bridge(cfg.server.ros2)
    bridge.start(session)
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and not all(w.get_matched_subscriptions() for t, w in bridge.writers.items()
                                                  if t != "/tf_static"):
        time.sleep(0.05)
    wall, frames = play(session, args.frames)
    time.sleep(1.0)
    bridge.close()
    session.stop()
    Path(out + ".stop").write_text("")
    sub.wait(timeout=60)
    lat = json.loads(Path(out).read_text())
    n = max(bridge.published_frames, 1)
    return {
        "bridge": "ros2", "source": args.source, "resolution": f"{args.width}x{args.height}", "frames": frames,
        "engine_fps": round(frames / wall, 1), "published_frames": bridge.published_frames,
        "superseded": bridge.superseded, "dropped": sum(bridge.dropped.values()),
        "latency_ms": {t: {"median": round(float(np.median(v)), 2), "p95": round(float(np.percentile(v, 95)), 2),
                           "n": len(v)} for t, v in lat.items() if v},
        "cpu_ms_per_frame": {"publisher_thread": round(1e3 * bridge.publish_cpu_s / n, 2),
                             "engine_thread_stepped": round(1e3 * bridge.stepped_cpu_s / max(frames, 1), 3)},
    }


def foxglove_subscriber(url: str, out: str, seconds: float) -> None:
    """Subscribe to every topic of the bridge at `url`; write {topic: [latency ms, ...]} to `out` when told to stop."""
    sys.path.insert(0, str(REPO))
    from tests.bridges.foxglove_client import FoxgloveClient

    c = FoxgloveClient(url)
    c.wait_for(lambda: "/hpt4m/bridge" in c.channels, timeout=10)
    c.subscribe(sorted(c.channels))
    c.start_reading()
    print("ready", flush=True)
    end = time.monotonic() + seconds
    while time.monotonic() < end and not os.path.exists(out + ".stop"):
        time.sleep(0.1)
    c.close()
    lat: dict = {}
    for topic, log_time, arrival, _ in c.received:
        lat.setdefault(topic, []).append((arrival - log_time) / 1e6)
    Path(out).write_text(json.dumps(lat))


def engine_fps_alone(cfg, args) -> float:
    """The same session, paced the same way, with no bridge: the engine's fps to compare with."""
    from hpt4m.sources import open_source
    from hpt4m_app.session import Session

    src = open_source(args.source, width=args.width, height=args.height) if args.source.startswith("synthetic:") \
        else open_source(args.source)
    session = Session(cfg, src, loop=False)
    wall, frames = play(session, args.frames)
    fps = frames / wall
    session.stop()
    return round(fps, 1)


def foxglove_part(args) -> dict:
    import socket

    import numpy as np

    from hpt4m.sources import open_source
    from hpt4m_app.bridges.foxglove import FoxgloveBridge
    from hpt4m_app.session import Session
    from hpt4m_app.settings import load_app_config

    cfg = load_app_config(args.config)
    if args.pose:
        cfg.thermal.pose = args.pose
    port = args.port
    if not port:
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            port = s.getsockname()[1]
    fox = cfg.server.foxglove
    src = open_source(args.source, width=args.width, height=args.height) if args.source.startswith("synthetic:") \
        else open_source(args.source)
    session = Session(cfg, src, loop=False)
    session.open()
    bridge = FoxgloveBridge("127.0.0.1", port, cloud_hz=fox.cloud_hz, thermal_hz=fox.thermal_hz,
                            scene_hz=fox.scene_hz, backlog=fox.backlog)
    bridge.start(session)
    tmp = tempfile.mkdtemp(prefix="hpt4m-bridge-latency-")
    out = os.path.join(tmp, "foxglove.json")
    sub = subprocess.Popen([sys.executable, __file__, "foxglove", "--subscriber", "--url", bridge.url, "--out", out,
                            "--seconds", "900"], stdout=subprocess.PIPE, text=True)
    assert sub.stdout.readline().strip() == "ready"
    time.sleep(0.5)  # its subscriptions reach the server
    wall, frames = play(session, args.frames)
    time.sleep(1.0)
    Path(out + ".stop").write_text("")
    sub.wait(timeout=60)
    bridge.close()
    session.stop()
    lat = json.loads(Path(out).read_text())
    n = max(bridge.frames_sent, 1)
    alone = engine_fps_alone(cfg, args) if args.baseline else None
    return {
        "bridge": "foxglove", "source": args.source, "resolution": f"{args.width}x{args.height}", "frames": frames,
        "engine_fps": round(frames / wall, 1), "engine_fps_without_bridge": alone, "frames_sent": bridge.frames_sent, "skipped": bridge.skipped,
        "received_frames": len(lat.get("/hpt4m/bridge", [])),
        "latency_ms": {t: {"median": round(float(np.median(v)), 2), "p95": round(float(np.percentile(v, 95)), 2),
                           "n": len(v)} for t, v in sorted(lat.items()) if v},
        "cpu_ms_per_frame": {"sender_thread": round(1e3 * bridge.sender_cpu_s / n, 2),
                             "engine_thread_stepped": round(1e3 * bridge.handoff_cpu_s / max(bridge.frames_seen, 1), 3),
                             "engine_thread_stepped_wall": round(1e3 * bridge.handoff_wall_s / max(bridge.frames_seen, 1), 3)},
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("bridge", nargs="?", choices=("ros2", "foxglove"), default="ros2", help="which bridge to measure")
    ap.add_argument("--source", default="synthetic:search-room")
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=480)
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--pose", choices=("truth", "tracked"), help="override thermal.pose")
    ap.add_argument("--config", help="a config file (as --config of the CLI)")
    ap.add_argument("--domain", type=int, default=97, help="ROS 2 / DDS domain of the measurement")
    ap.add_argument("--loopback", action="store_true", help="keep DDS on lo (tests/data/cyclonedds-lo.xml)")
    ap.add_argument("--port", type=int, default=0, help="Foxglove: the server's port (default: a free one)")
    ap.add_argument("--baseline", action="store_true", help="Foxglove: also play the frames with no bridge (engine fps)")
    ap.add_argument("--url", help=argparse.SUPPRESS)
    ap.add_argument("--subscriber", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--out", help=argparse.SUPPRESS)
    ap.add_argument("--seconds", type=float, default=900, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.loopback:
        os.environ["CYCLONEDDS_URI"] = LOOPBACK.as_uri()  # before any participant; the subscriber inherits it
    if args.subscriber:
        if args.bridge == "foxglove":
            foxglove_subscriber(args.url, args.out, args.seconds)
        else:
            ros2_subscriber(args.domain, args.out, args.seconds)
        return 0
    from hpt4m_app.threads import limit_blas_threads

    limit_blas_threads()
    print(json.dumps(foxglove_part(args) if args.bridge == "foxglove" else ros2_part(args), indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
