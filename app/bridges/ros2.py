"""The ROS 2 bridge: a session's results as ROS 2 topics over DDS (Cyclone DDS, no ROS installation), which a
ROS 2 node on rmw_cyclonedds_cpp sees as any other node's.

    /tf               tf2_msgs/TFMessage              world -> camera (optical) -> head, every frame
    /tf_static        tf2_msgs/TFMessage              camera (optical) -> camera_link (REP-103 body axes); transient local
    /hpt4m/head_pose  geometry_msgs/PoseStamped       the head in the world frame
    /hpt4m/thermal    sensor_msgs/PointCloud2         warm voxels: x y z (float32, world) heat (float32 0..1) rgb (packed)
    /hpt4m/ooi        visualization_msgs/MarkerArray  instances: a cube coloured by state and a label each
    /hpt4m/events     std_msgs/String                 one JSON object each: type_found, discovery, alert, dropped

Threads: `stepped()` runs on the engine thread and only keeps the newest (frame, result) and queues the frame's
OOI events; a publisher thread of its own builds and writes the messages. A frame the publisher had no time for is
superseded (counted); a reliable write that finds a subscriber's history full (a stalled subscriber) waits at
most hpt4m.ros2.dds.MAX_BLOCKING_MS and is dropped (counted per topic, and said on /hpt4m/events as "dropped").
Each message's DDS source timestamp is the wall time the engine's result was ready, so a subscriber measures
the latency from it; header stamps are the frame's source time (a ros2: source's own stamps, else the wall clock
at the first frame plus the frame's time).
"""

from __future__ import annotations

import json
import threading
import time
from collections import deque
from typing import Any, Optional

import numpy as np

from hpt4m.errors import DependencyError
from hpt4m.ooi.instance_map import STATE_COLORS, UNDISCOVERED
from hpt4m.types import Frame, FrameResult
from hpt4m_app.bridges import Bridge
from hpt4m_app.session import Session
from hpt4m_app.state.coloring import ALERT_COLOR
from hpt4m_app.state.events import event_line

TOPICS = ("/tf", "/tf_static", "/hpt4m/head_pose", "/hpt4m/thermal", "/hpt4m/ooi", "/hpt4m/events")
EVENT_TYPES = {"ooi_type": "type_found", "instance_discovered": "discovery", "subject_lost": "alert"}
BOX_M = 0.15  # an instance's cube edge (an instance has a position, no extent); alerted ones get the alert's 0.35 m
ALERT_BOX_M = 0.35


class Ros2Bridge(Bridge):
    """Publishes a session on ROS 2 topics (see the module docstring). `config`: the server.ros2 section."""

    name = "ros2"

    def __init__(self, config: Any) -> None:
        self.config = config
        self.session: Optional[Session] = None
        self.node: Any = None
        self.writers: dict[str, Any] = {}
        self.sent: dict[str, int] = {t: 0 for t in TOPICS}
        self.dropped: dict[str, int] = {t: 0 for t in TOPICS}
        self.superseded = 0  # frames replaced by a newer one before the publisher took them
        self.published_frames = 0
        self.publish_cpu_s = 0.0  # CPU time of the publisher thread's work (thread_time), for bridge_latency
        self.stepped_cpu_s = 0.0  # CPU time stepped() took on the engine thread
        self._pending: Optional[tuple[int, Frame, FrameResult]] = None
        self._events: deque = deque(maxlen=1000)
        self._lock = threading.Lock()
        self._wake = threading.Event()
        self._stop = threading.Event()
        self._thread: Optional[threading.Thread] = None
        self._stamp_offset: Optional[float] = None
        self._drops_told = 0
        self._drops_told_at = 0.0
        self._alerted: set[int] = set()  # instance ids left undiscovered by the latest alert
        self.errors = 0  # frames whose messages could not be built or written (said once per kind in the events)
        self._errors_told: set[str] = set()

    # ------------------------------------------------------------ life cycle

    def start(self, session: Session) -> None:
        from hpt4m.ros2 import msgs as M
        from hpt4m.ros2.dds import Participant

        c = self.config
        self.session = session
        self.node = Participant(c.domain_id, config=c.dds_config, interface=c.interface)
        types = {"/tf": M.TFMessage, "/tf_static": M.TFMessage, "/hpt4m/head_pose": M.PoseStamped,
                 "/hpt4m/thermal": M.PointCloud2, "/hpt4m/ooi": M.MarkerArray, "/hpt4m/events": M.String}
        try:
            for topic, msg_type in types.items():
                static = topic == "/tf_static"
                self.writers[topic] = self.node.writer(topic, msg_type, transient_local=static, depth=1 if static else 10)
            self._write("/tf_static", self._static_tf(), time.time_ns())
        except BaseException:
            self.close()
            raise
        session.listeners.append(self)
        self._thread = threading.Thread(target=self._run, name="hpt4m-ros2", daemon=True)
        self._thread.start()

    def close(self) -> None:
        self._stop.set()
        self._wake.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
            self._thread = None
        if self.session is not None and self in self.session.listeners:
            self.session.listeners.remove(self)
        if self.node is not None:
            self.node.close()
            self.node = None
        self.writers.clear()

    def status(self) -> str:
        subs = 0
        for w in self.writers.values():
            try:
                subs = max(subs, len(w.get_matched_subscriptions()))
            except Exception:  # the participant is closing
                pass
        dropped = sum(self.dropped.values())
        domain = self.node.domain_id if self.node is not None else self.config.domain_id
        return (f"ROS 2 (DDS domain {domain}): {len(TOPICS)} topics, {subs} subscriber(s), {self.published_frames} frames "
                f"published, {self.superseded} superseded, {dropped} messages dropped")

    # ------------------------------------------------------------ the engine thread

    def opened(self, session: Session) -> None:
        self._stamp_offset = None  # a new source: its own clock
        self._alerted = set()

    def stepped(self, frame: Frame, result: FrameResult) -> None:
        t0, now = time.thread_time(), time.time_ns()
        replaying = self.session is not None and self.session.replaying
        with self._lock:
            if self._pending is not None:
                self.superseded += 1
            self._pending = (now, frame, result)
            if result.ooi is not None and not replaying:
                for e in result.ooi.events:
                    if e.event in EVENT_TYPES:
                        self._events.append((now, frame, e))
        self._wake.set()
        self.stepped_cpu_s += time.thread_time() - t0

    def alert_cleared(self) -> None:
        self._alerted = set()

    # ------------------------------------------------------------ the publisher thread

    def _run(self) -> None:
        while not self._stop.is_set():
            self._wake.wait(0.5)
            self._wake.clear()
            with self._lock:
                pending, self._pending = self._pending, None
                events = list(self._events)
                self._events.clear()
            t0 = time.thread_time()
            try:
                for now, frame, e in events:
                    self._publish_event(now, frame, e)
                if pending is not None:
                    self._publish_frame(*pending)
                    self.published_frames += 1
                self._tell_drops()
            except Exception as e:  # keep publishing the next frames; say what failed, once per kind of failure
                why = f"ROS 2 bridge: {type(e).__name__}: {e}"
                self.errors += 1
                if self.session is not None and why not in self._errors_told:
                    self._errors_told.add(why)
                    self.session.events.add(self.session.now(), "error", why)
            self.publish_cpu_s += time.thread_time() - t0

    def _write(self, topic: str, msg: Any, source_ns: int) -> None:
        from cyclonedds.core import DDSException

        try:
            self.writers[topic].write(msg, timestamp=source_ns)
            self.sent[topic] += 1
        except DDSException:  # a reliable subscriber's history is full (stalled): waited MAX_BLOCKING_MS, dropped
            self.dropped[topic] += 1

    def _stamp(self, frame: Frame) -> float:
        if self._stamp_offset is None:
            src = self.session.source if self.session is not None else None
            origin = getattr(src, "stamp_origin", None)  # a ros2: source's first stamp: its own clock
            self._stamp_offset = float(origin) if origin is not None else time.time() - float(frame.timestamp)
        return self._stamp_offset + float(frame.timestamp)

    def _static_tf(self) -> Any:
        from hpt4m.geometry import invert_T
        from hpt4m.ros2 import msgs as M
        from hpt4m.ros2.dds import transform_stamped
        from hpt4m.sources.tf import T_BODY_OPTICAL

        c = self.config
        return M.TFMessage(transforms=[transform_stamped(time.time(), c.camera_frame, c.camera_frame + "_link",
                                                         invert_T(T_BODY_OPTICAL))])

    def _publish_frame(self, now: int, frame: Frame, result: FrameResult) -> None:
        from hpt4m.ros2 import msgs as M
        from hpt4m.ros2.dds import to_pose, to_stamp, transform_stamped

        c, t = self.config, self._stamp(frame)
        T_wc = np.asarray(result.T_world_camera, dtype=np.float64)
        tfs = [transform_stamped(t, c.world_frame, c.camera_frame, T_wc)]
        if result.pose is not None:
            T_ch = np.asarray(result.pose.T_camera_head, dtype=np.float64)
            tfs.append(transform_stamped(t, c.camera_frame, c.head_frame, T_ch))
            self._write("/hpt4m/head_pose", M.PoseStamped(header=M.Header(stamp=to_stamp(t), frame_id=c.world_frame),
                                                          pose=to_pose(T_wc @ T_ch)), now)
        self._write("/tf", M.TFMessage(transforms=tfs), now)
        self._write("/hpt4m/thermal", thermal_cloud(result, to_stamp(t), c.world_frame), now)
        if result.ooi is not None:
            self._write("/hpt4m/ooi", ooi_markers(result, to_stamp(t), c.world_frame, self._alerted), now)

    def _publish_event(self, now: int, frame: Frame, event: Any) -> None:
        from hpt4m.ros2 import msgs as M

        kind = EVENT_TYPES[event.event]
        if kind == "alert":
            self._alerted = {i.id for i in event.undiscovered}
        engine = self.session.engine if self.session is not None else None
        _t, _k, text = event_line(event, engine.config.people if engine is not None else None)  # names, not ids
        body = {"type": kind, "text": text, "stamp": self._stamp(frame), "frame_id": self.config.world_frame,
                **event.to_dict()}
        self._write("/hpt4m/events", M.String(data=json.dumps(body, default=float)), now)

    def _tell_drops(self) -> None:
        """Say on /hpt4m/events how many messages were dropped, at most once a second while it grows."""
        from hpt4m.ros2 import msgs as M

        total = sum(v for k, v in self.dropped.items() if k != "/hpt4m/events")
        mono = time.monotonic()
        if total > self._drops_told and mono - self._drops_told_at >= 1.0:
            self._drops_told, self._drops_told_at = total, mono
            body = {"type": "dropped", "total": total, "superseded": self.superseded,
                    "per_topic": {k: v for k, v in self.dropped.items() if v},
                    "text": f"{total} messages dropped for subscribers that did not keep up"}
            self._write("/hpt4m/events", M.String(data=json.dumps(body)), time.time_ns())


def thermal_cloud(result: FrameResult, stamp: Any, frame_id: str) -> Any:
    """The warm voxels as sensor_msgs/PointCloud2: x y z heat (float32) and rgb (PCL's packed 0x00RRGGBB as
    float32 bits, what RViz's RGB8 colour transformer reads)."""
    from hpt4m.ros2 import msgs as M

    F = M.PointFieldConst
    xyz = np.asarray(result.voxel_centres, dtype=np.float32).reshape(-1, 3)
    n = len(xyz)
    pts = np.empty(n, dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("heat", "<f4"), ("rgb", "<u4")])
    pts["x"], pts["y"], pts["z"] = xyz[:, 0], xyz[:, 1], xyz[:, 2]
    pts["heat"] = np.asarray(result.voxel_heat, dtype=np.float32).reshape(-1)[:n]
    rgb = np.asarray(result.voxel_colors, dtype=np.uint32).reshape(-1, 3)[:n]
    pts["rgb"] = (rgb[:, 0] << 16) | (rgb[:, 1] << 8) | rgb[:, 2]
    # rgb is declared FLOAT32 (its bits are the packed uint32), PCL's and RViz's convention
    fields = [M.PointField(name=name, offset=4 * k, datatype=F.FLOAT32, count=1)
              for k, name in enumerate(("x", "y", "z", "heat", "rgb"))]
    return M.PointCloud2(header=M.Header(stamp=stamp, frame_id=frame_id), height=1, width=n, fields=fields,
                         is_bigendian=False, point_step=20, row_step=20 * n, data=pts.tobytes(), is_dense=True)


def ooi_markers(result: FrameResult, stamp: Any, frame_id: str, alerted: set) -> Any:
    """The OOI instances as a MarkerArray: DELETEALL first (an instance the map dropped goes), then per instance a
    cube in its state's colour (the alert's, larger, for one left undiscovered by the alert) and its label."""
    from hpt4m.ros2 import msgs as M
    from hpt4m.ros2.dds import to_pose

    K = M.MarkerConst
    header = M.Header(stamp=stamp, frame_id=frame_id)
    markers = [M.Marker(header=header, ns="hpt4m/ooi", action=K.DELETEALL)]
    for inst in result.ooi.instances:
        T = np.eye(4)
        T[:3, 3] = inst.position_world
        flagged = inst.id in alerted and inst.state == UNDISCOVERED
        rgb = np.asarray(ALERT_COLOR if flagged else STATE_COLORS.get(inst.state, (255, 255, 255)), float) / 255
        size = ALERT_BOX_M if flagged else BOX_M
        color = M.ColorRGBA(r=float(rgb[0]), g=float(rgb[1]), b=float(rgb[2]), a=0.6)
        markers.append(M.Marker(header=header, ns="hpt4m/ooi", id=int(inst.id), type=K.CUBE, action=K.ADD,
                                pose=to_pose(T), scale=M.Vector3(x=size, y=size, z=size), color=color))
        T[2, 3] += size / 2 + 0.08
        markers.append(M.Marker(header=header, ns="hpt4m/ooi_labels", id=int(inst.id), type=K.TEXT_VIEW_FACING,
                                action=K.ADD, pose=to_pose(T), scale=M.Vector3(z=0.08),
                                color=M.ColorRGBA(r=1.0, g=1.0, b=1.0, a=1.0),
                                text=f"{inst.name} {inst.state}" + (" (LEFT UNDISCOVERED)" if flagged else "")))
    return M.MarkerArray(markers=markers)


def check_available() -> None:
    """Raise DependencyError with the install hint when cyclonedds is missing."""
    try:
        import cyclonedds  # noqa: F401
    except ImportError:
        raise DependencyError("--ros2 needs the Cyclone DDS Python binding: pip install cyclonedds") from None
