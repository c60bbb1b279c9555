"""Cyclone DDS participants that ROS 2 nodes on rmw_cyclonedds_cpp see as ROS 2 nodes: the domain (ROS_DOMAIN_ID),
the `rt/` topic names, ROS 2's QoS profiles, and conversions between HPT4M's 4x4 transforms and stamps and the
ROS 2 messages of hpt4m.ros2.msgs.

ROS 2's conventions (design.ros2.org, "Topic and Service name mapping to DDS"; rmw_cyclonedds_cpp): topic `/a/b`
is DDS topic `rt/a/b`; a message type `pkg/msg/T` is DDS type `pkg::msg::dds_::T_`; the default QoS is reliable,
volatile, keep last 10; tf2's static broadcaster is reliable, transient local, keep last 1; the domain is
ROS_DOMAIN_ID (0 when unset).
"""

from __future__ import annotations

import os
from typing import Any, Optional

import numpy as np

from ..errors import ConfigError
from ..geometry import R_to_quat, make_T, quat_to_R
from . import msgs as M

DEFAULT_DEPTH = 10  # ROS 2's default QoS history depth
# How long a reliable writer may wait for room in its history when a subscriber does not acknowledge (stalled,
# or slow): then the write fails and the message is counted as dropped. Never long: a writer waits on the
# publishing thread, and the next frame is due 33 ms later.
MAX_BLOCKING_MS = 5.0
_DOMAINS: dict[int, tuple[str, Any]] = {}  # domain id -> (its XML config, the cyclonedds Domain made with it)


def ros_topic(name: str) -> str:
    """'/hpt4m/thermal' -> 'rt/hpt4m/thermal' (ROS 2's prefix for topics)."""
    return "rt/" + name.lstrip("/")


def domain_from_env(domain_id: int = -1) -> int:
    """The DDS domain: `domain_id` when >= 0, else ROS_DOMAIN_ID (0 when unset), as ROS 2 chooses it."""
    if domain_id >= 0:
        return int(domain_id)
    raw = os.environ.get("ROS_DOMAIN_ID", "").strip()
    if not raw:
        return 0
    try:
        value = int(raw)
    except ValueError:
        raise ConfigError(f"ROS_DOMAIN_ID={raw!r} is not a number; set it to a ROS 2 domain id 0..232 "
                          "(or unset it for 0)") from None
    if not 0 <= value <= 232:
        raise ConfigError(f"ROS_DOMAIN_ID={value} is out of ROS 2's range 0..232")
    return value


def interface_config(interface: str) -> str:
    """A Cyclone DDS XML configuration that keeps the participant on one network interface (e.g. 'lo'); on
    the loopback interface, which carries no multicast, discovery goes by unicast to 127.0.0.1."""
    loopback = interface == "lo" or interface.startswith("127.")
    extra = ("<AllowMulticast>false</AllowMulticast>" if loopback else "")
    peers = ("<Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>40"
             "</MaxAutoParticipantIndex><Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery>" if loopback else "")
    attr = "address" if interface[:1].isdigit() else "name"
    return (f'<CycloneDDS><Domain Id="any"><General><Interfaces><NetworkInterface {attr}="{interface}"/>'
            f"</Interfaces>{extra}</General>{peers}</Domain></CycloneDDS>")


class Participant:
    """One DDS participant on a domain, with ROS 2 topic names and QoS: `writer('/tf', TFMessage)`,
    `reader('/camera/color/image_raw', Image)`. `config`: a Cyclone DDS XML file or text (empty: CYCLONEDDS_URI or
    Cyclone's defaults); `interface`: keep to one network interface (overrides `config`)."""

    def __init__(self, domain_id: int = -1, *, config: str = "", interface: str = "") -> None:
        from cyclonedds.core import DDSException
        from cyclonedds.domain import Domain, DomainParticipant

        self.domain_id = domain_from_env(domain_id)
        xml = interface_config(interface) if interface else config
        if xml and not xml.lstrip().startswith("<") and "://" not in xml:
            if not os.path.isfile(xml):
                raise ConfigError(f"server.ros2.config: {xml}: no such Cyclone DDS XML file")
            xml = "file://" + os.path.abspath(xml)
        try:
            # a Domain made with a config before the participant gives the participant that config; a process
            # makes one per domain id (a second is refused), which every later participant on it shares
            if xml:
                made = _DOMAINS.get(self.domain_id)
                if made is None:
                    _DOMAINS[self.domain_id] = (xml, Domain(self.domain_id, xml))
                elif made[0] != xml:
                    raise ConfigError(f"DDS domain {self.domain_id} is already set up in this process with another "
                                      "Cyclone DDS config; give every participant on it the same one")
            self.dp = DomainParticipant(self.domain_id)
        except DDSException as e:
            raise ConfigError(f"cannot join DDS domain {self.domain_id} ({e}); check the Cyclone DDS config "
                              f"({xml or os.environ.get('CYCLONEDDS_URI') or 'defaults'})") from None
        self._topics: dict[str, Any] = {}

    def topic(self, name: str, msg_type: type) -> Any:
        from cyclonedds.topic import Topic

        if name not in self._topics:
            self._topics[name] = Topic(self.dp, ros_topic(name), msg_type)
        return self._topics[name]

    def writer(self, name: str, msg_type: type, *, transient_local: bool = False, depth: int = DEFAULT_DEPTH) -> Any:
        from cyclonedds.pub import DataWriter

        return DataWriter(self.dp, self.topic(name, msg_type), qos=ros_qos(transient_local=transient_local, depth=depth,
                                                                           writer=True))

    def reader(self, name: str, msg_type: type, *, transient_local: bool = False, depth: int = DEFAULT_DEPTH,
               best_effort: bool = False, listener: Any = None) -> Any:
        """A reader; `best_effort` matches every writer (a camera driver's sensor-data QoS is best effort, and a
        reliable reader does not match a best-effort writer)."""
        from cyclonedds.sub import DataReader

        qos = ros_qos(transient_local=transient_local, depth=depth, best_effort=best_effort)
        return DataReader(self.dp, self.topic(name, msg_type), qos=qos, listener=listener)

    def close(self) -> None:
        """Delete the participant and everything it made (its readers and writers leave the domain)."""
        dp, self.dp = getattr(self, "dp", None), None
        if dp is not None:
            # cyclonedds keeps every entity in a registry and deletes it (dds_delete: with its readers and
            # writers) in Entity.__del__; dropping our reference would not reach it
            dp.__del__()
        self._topics.clear()


def ros_qos(*, transient_local: bool = False, depth: int = DEFAULT_DEPTH, writer: bool = False,
            best_effort: bool = False) -> Any:
    """ROS 2's default QoS (reliable, volatile, keep last `depth`), or tf_static's (transient local). A writer's
    reliable writes wait at most MAX_BLOCKING_MS for a subscriber that does not acknowledge."""
    from cyclonedds.qos import Policy, Qos
    from cyclonedds.util import duration

    blocking = duration(milliseconds=MAX_BLOCKING_MS) if writer else duration(milliseconds=100)
    reliability = Policy.Reliability.BestEffort if best_effort else Policy.Reliability.Reliable(max_blocking_time=blocking)
    return Qos(reliability,
               Policy.Durability.TransientLocal if transient_local else Policy.Durability.Volatile,
               Policy.History.KeepLast(depth))


# ---------------------------------------------------------------- conversions


def to_stamp(seconds: float) -> M.Time:
    """Seconds (a ROS time, e.g. since the epoch) -> builtin_interfaces/Time."""
    sec = int(np.floor(seconds))
    ns = int(round((float(seconds) - sec) * 1e9))  # the fraction alone: seconds * 1e9 would round at epoch times
    sec, ns = sec + ns // 10**9, ns % 10**9
    return M.Time(sec=sec, nanosec=ns)


def stamp_to_seconds(stamp: M.Time) -> float:
    return float(stamp.sec) + 1e-9 * float(stamp.nanosec)


def to_transform(T: np.ndarray) -> M.Transform:
    """A 4x4 rigid transform -> geometry_msgs/Transform (ROS quaternions are x, y, z, w)."""
    w, x, y, z = R_to_quat(np.asarray(T)[:3, :3])
    t = np.asarray(T, dtype=np.float64)[:3, 3]
    return M.Transform(translation=M.Vector3(x=float(t[0]), y=float(t[1]), z=float(t[2])),
                       rotation=M.Quaternion(x=float(x), y=float(y), z=float(z), w=float(w)))


def to_pose(T: np.ndarray) -> M.Pose:
    tr = to_transform(T)
    v = tr.translation
    return M.Pose(position=M.Point(x=v.x, y=v.y, z=v.z), orientation=tr.rotation)


def transform_matrix(tr: Any) -> np.ndarray:
    """geometry_msgs/Transform (or Pose) -> 4x4."""
    p = tr.translation if hasattr(tr, "translation") else tr.position
    q = tr.rotation if hasattr(tr, "rotation") else tr.orientation
    return make_T(quat_to_R(np.array([q.w, q.x, q.y, q.z])), np.array([p.x, p.y, p.z]))


def transform_stamped(seconds: float, parent: str, child: str, T: np.ndarray) -> M.TransformStamped:
    return M.TransformStamped(header=M.Header(stamp=to_stamp(seconds), frame_id=parent), child_frame_id=child,
                              transform=to_transform(T))


def valid(sample: Any, msg_type: type) -> Optional[Any]:
    """The sample when it is a message (a reader also hands out 'invalid samples' for a writer that left)."""
    return sample if isinstance(sample, msg_type) else None
