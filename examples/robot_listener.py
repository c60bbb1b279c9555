#!/usr/bin/env python3
"""A robot's listener for HPT4M, as a lab would write it: plain Cyclone DDS (pip install cyclonedds), no ROS
installation and nothing from HPT4M. It subscribes to HPT4M's /hpt4m/events and /tf, and when the subject-left
alert fires it prints where the objects left undiscovered are: in the world frame, and in the frame the robot
wants (--frame, looked up in /tf), with their distance from the subject's head.

    python examples/robot_listener.py                       # ROS_DOMAIN_ID's domain, until the first alert
    python examples/robot_listener.py --domain 7 --frame hpt4m_camera --timeout 600

A ROS 2 node on rmw_cyclonedds_cpp talks to the same topics; this one declares the few ROS 2 message types it
needs itself, as IDL structs with ROS 2's DDS names (pkg::msg::dds_::Type_) and topic prefix (rt/).
"""

import argparse
import json
import math
import os
import sys
import time
from dataclasses import dataclass, field

from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import float64, int32, sequence, uint32
from cyclonedds.qos import Policy, Qos
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration


# --- the ROS 2 messages we read (builtin_interfaces, std_msgs, geometry_msgs, tf2_msgs), field for field


@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32 = 0
    nanosec: uint32 = 0


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time = field(default_factory=Time)
    frame_id: str = ""


@dataclass
class String(IdlStruct, typename="std_msgs::msg::dds_::String_"):
    data: str = ""


@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0
    w: float64 = 1.0


@dataclass
class Transform(IdlStruct, typename="geometry_msgs::msg::dds_::Transform_"):
    translation: Vector3 = field(default_factory=Vector3)
    rotation: Quaternion = field(default_factory=Quaternion)


@dataclass
class TransformStamped(IdlStruct, typename="geometry_msgs::msg::dds_::TransformStamped_"):
    header: Header = field(default_factory=Header)
    child_frame_id: str = ""
    transform: Transform = field(default_factory=Transform)


@dataclass
class TFMessage(IdlStruct, typename="tf2_msgs::msg::dds_::TFMessage_"):
    transforms: sequence[TransformStamped] = field(default_factory=list)


# --- a small tf buffer: the newest transform of each child frame, composed up to a common root. A ROS 2 node would
# use tf2_ros.Buffer; without ROS, these few lines (no numpy either) are all a listener needs.


def rotate(q, v):
    """Rotate vector v by unit quaternion q = (x, y, z, w)."""
    x, y, z, w = q
    vx, vy, vz = v
    tx, ty, tz = 2 * (y * vz - z * vy), 2 * (z * vx - x * vz), 2 * (x * vy - y * vx)
    return (vx + w * tx + y * tz - z * ty, vy + w * ty + z * tx - x * tz, vz + w * tz + x * ty - y * tx)


def conj(q):
    return (-q[0], -q[1], -q[2], q[3])


class TfBuffer:
    def __init__(self):
        self.parent = {}  # child -> (parent, translation, rotation)

    def add(self, msg):
        for ts in msg.transforms:
            t, r = ts.transform.translation, ts.transform.rotation
            self.parent[ts.child_frame_id] = (ts.header.frame_id, (t.x, t.y, t.z), (r.x, r.y, r.z, r.w))

    def to_root(self, frame, p):
        """Point p in `frame` -> (root frame, point in it)."""
        seen = set()
        while frame in self.parent and frame not in seen:
            seen.add(frame)
            parent, t, q = self.parent[frame]
            p = tuple(a + b for a, b in zip(rotate(q, p), t))
            frame = parent
        return frame, p

    def from_root(self, frame, p_root):
        """Point in frame's root -> point in `frame` (inverting the chain)."""
        chain, f = [], frame
        while f in self.parent and f not in chain:
            chain.append(f)
            f = self.parent[f][0]
        for f in reversed(chain):
            _parent, t, q = self.parent[f]
            p_root = rotate(conj(q), tuple(a - b for a, b in zip(p_root, t)))
        return p_root


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--domain", type=int, default=int(os.environ.get("ROS_DOMAIN_ID", "0") or 0),
                    help="DDS domain (default: ROS_DOMAIN_ID, else 0)")
    ap.add_argument("--frame", default="", help="also give the positions in this tf frame (e.g. base_link)")
    ap.add_argument("--head-frame", default="hpt4m_head", help="the subject's head frame on /tf")
    ap.add_argument("--timeout", type=float, default=0.0, help="give up after this many seconds (0: never)")
    ap.add_argument("--keep", action="store_true", help="keep listening after the first alert")
    args = ap.parse_args(argv)

    dp = DomainParticipant(args.domain)
    ros_default = Qos(Policy.Reliability.Reliable(max_blocking_time=duration(milliseconds=100)),
                      Policy.Durability.Volatile, Policy.History.KeepLast(10))
    events = DataReader(dp, Topic(dp, "rt/hpt4m/events", String), qos=ros_default)
    tf_reader = DataReader(dp, Topic(dp, "rt/tf", TFMessage), qos=ros_default)
    tf = TfBuffer()
    print(f"robot_listener: listening on DDS domain {args.domain} to /hpt4m/events and /tf", flush=True)
    start = time.monotonic()
    while not args.timeout or time.monotonic() - start < args.timeout:
        for msg in tf_reader.take(50):
            if isinstance(msg, TFMessage):
                tf.add(msg)
        for msg in events.take(10):
            if not isinstance(msg, String):
                continue
            event = json.loads(msg.data)
            if event.get("type") != "alert":
                print(f"event: {event.get('type')}: {event.get('text', '')}", flush=True)
                continue
            world = event.get("frame_id", "world")
            print(f"ALERT: {event.get('text', '')}", flush=True)
            head_root, head = tf.to_root(args.head_frame, (0.0, 0.0, 0.0))
            for obj in event.get("undiscovered", []):
                x, y, z = obj["position"]
                line = f"  undiscovered {obj['cls']} #{obj['number'] or obj['id']}: ({x:.3f}, {y:.3f}, {z:.3f}) m in {world}"
                if head_root == world and args.head_frame in tf.parent:
                    line += f", {math.dist(head, (x, y, z)):.2f} m from the subject's last head position"
                if args.frame:
                    root, _ = tf.to_root(args.frame, (0.0, 0.0, 0.0))
                    if root == world:
                        fx, fy, fz = tf.from_root(args.frame, (x, y, z))
                        line += f"; ({fx:.3f}, {fy:.3f}, {fz:.3f}) m in {args.frame}"
                    else:
                        line += f"; {args.frame} is not on /tf under {world}"
                print(line, flush=True)
            if not event.get("undiscovered"):
                print("  (none left undiscovered)", flush=True)
            if not args.keep:
                return 0
        time.sleep(0.02)
    print(f"robot_listener: no alert within {args.timeout:g} s", file=sys.stderr, flush=True)
    return 1


if __name__ == "__main__":
    sys.exit(main())
