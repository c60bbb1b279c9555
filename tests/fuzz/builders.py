"""Small valid inputs of every reader, built in the test, that the fuzz tests mutate: a hand-written .oni (the ONI
container as OpenNI2's DataRecords.cpp lays it out, 16zP/16zT depth and raw RGB888 colour), ROS1 and ROS2 bags
of sensor_msgs/Image through rosbags, an HPT4M recording (the real RecordingWriter), TUM and image folders."""

from __future__ import annotations

import struct
from pathlib import Path
from typing import Any, Optional

import numpy as np

from tests.helpers import H, W, make_frame_arrays, write_image_folder, write_tum  # noqa: F401  (re-exported)

# ---------------------------------------------------------------- ONI


def _string(s: str) -> bytes:
    raw = s.encode("latin-1") + b"\0"
    return struct.pack("<I", len(raw)) + raw


def _record(rtype: int, node_id: int, fields: bytes, payload: bytes = b"") -> bytes:
    hsize = 28  # file format 1.0.1.0: a 64-bit undo position
    return struct.pack("<4sIIIIQ", b"NIR\0", rtype, node_id, hsize + len(fields), len(payload), 0) + fields + payload


def encode_16z(values: np.ndarray, table: Optional[np.ndarray] = None) -> bytes:
    """A 16zP stream (16zT with `table`): the first value, then each next one as an absolute escape (0xFF, then a
    big-endian 15-bit value) or, when equal to the one before, half of a zero-delta pair (0x66)."""
    v = values.astype(np.int64).ravel()
    if table is not None:
        lookup = {int(x): i for i, x in enumerate(table)}
        v = np.array([lookup[int(x)] for x in v], np.int64)
    out = bytearray(struct.pack("<H", int(v[0])))
    i = 1
    while i < v.size:
        if i + 1 < v.size and v[i] == v[i - 1] and v[i + 1] == v[i]:
            out.append(0x66)  # two deltas of 0
            i += 2
            continue
        out += bytes((0xFF, (int(v[i]) >> 8) & 0x7F, int(v[i]) & 0xFF))
        i += 1
    if table is not None:
        out = bytearray(struct.pack("<H", table.size) + table.astype("<u2").tobytes()) + out
    return bytes(out)


def write_oni(path: Path, n: int = 3, *, depth_codec: str = "16zT") -> Path:
    """A .oni of n make_frame_arrays frames (W x H, 30 fps): node 1 depth (mm, `depth_codec`), node 2 RGB888."""
    NODE_ADDED, INT_PROP, GENERAL_PROP, NEW_DATA, END = 0x0D, 0x03, 0x06, 0x0A, 0x0B
    recs = [b"NI10" + struct.pack("<BBHIQI", 1, 0, 1, 0, int(n * 33_333), 2)]
    for node, ntype, codec, fmt in ((1, 2, depth_codec, 100), (2, 3, "NONE", 200)):
        recs.append(_record(NODE_ADDED, node, _string(f"node{node}") + struct.pack("<I4sIQQ", ntype, codec.encode(), n, 0, 0)))
        recs.append(_record(GENERAL_PROP, node, _string("xnMapOutputMode") + struct.pack("<IIII", 12, W, H, 30)))
        recs.append(_record(INT_PROP, node, _string("oniPixelFormat") + struct.pack("<Iq", 8, fmt)))
        recs.append(_record(GENERAL_PROP, node, _string("xnFOV") + struct.pack("<Idd", 16, 1.0, 0.78)))
    for i in range(n):
        color, depth = make_frame_arrays(i)
        mm = np.rint(depth * 1000).astype(np.uint16)
        if depth_codec == "16zT":
            dpay = encode_16z(mm, table=np.unique(mm))
        elif depth_codec == "16zP":
            dpay = encode_16z(mm)
        else:
            dpay = mm.astype("<u2").tobytes()
        ts = i * 33_333
        recs.append(_record(NEW_DATA, 1, struct.pack("<QI", ts, i), dpay))
        recs.append(_record(NEW_DATA, 2, struct.pack("<QI", ts, i), color.tobytes()))
    recs.append(_record(END, 0, b""))
    path.write_bytes(b"".join(recs))
    return path


# ---------------------------------------------------------------- ROS bags


def image_message(typestore: Any, t_ns: int, *, encoding: str, height: int, width: int, step: int, data: np.ndarray,
                  frame_id: str = "camera_color_optical_frame", is_bigendian: int = 0) -> Any:
    T = typestore.types
    hdr = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=t_ns // 10**9, nanosec=t_ns % 10**9),
                                   frame_id=frame_id)
    return T["sensor_msgs/msg/Image"](header=hdr, height=height, width=width, encoding=encoding,
                                      is_bigendian=is_bigendian, step=step, data=np.asarray(data, np.uint8).ravel())


def valid_image_pair(typestore: Any, i: int, *, depth_encoding: str = "16UC1", depth: Optional[np.ndarray] = None) -> tuple:
    """(colour, depth) sensor_msgs/Image of make_frame_arrays frame i (depth 16UC1 mm or 32FC1 m, `depth` overriding)."""
    c, d = make_frame_arrays(i)
    if depth is not None:
        d = depth
    t = 10**9 + i * 33_333_333
    color = image_message(typestore, t, encoding="rgb8", height=H, width=W, step=W * 3, data=c)
    if depth_encoding == "32FC1":
        raw = np.frombuffer(d.astype("<f4").tobytes(), np.uint8)
        dm = image_message(typestore, t, encoding="32FC1", height=H, width=W, step=W * 4, data=raw)
    else:
        raw = np.frombuffer(np.rint(d * 1000).astype("<u2").tobytes(), np.uint8)
        dm = image_message(typestore, t, encoding="16UC1", height=H, width=W, step=W * 2, data=raw)
    return color, dm


def write_bag(path: Path, pairs: list[tuple], *, ros1: bool = False, stamps_ns: Optional[list[int]] = None) -> Path:
    """A bag of (colour, depth) Image message pairs on /camera/color/image_raw and /camera/depth/image_raw, at
    each colour message's header stamp (or `stamps_ns`): ROS1 `path` (.bag) or a ROS2 MCAP bag folder `path`."""
    from rosbags.typesys import Stores, get_typestore

    if ros1:
        from rosbags.rosbag1 import Writer

        ts = get_typestore(Stores.ROS1_NOETIC)
        ser = ts.serialize_ros1
        kind = "sensor_msgs/msg/Image"
        w = Writer(path)
        w.open()
        conns = {t: w.add_connection(t, kind, typestore=ts) for t in ("/camera/color/image_raw", "/camera/depth/image_raw")}
    else:
        from rosbags.rosbag2 import StoragePlugin, Writer

        ts = get_typestore(Stores.ROS2_HUMBLE)
        ser = ts.serialize_cdr
        kind = "sensor_msgs/msg/Image"
        w = Writer(path, version=8, storage_plugin=StoragePlugin.MCAP)
        w.open()
        conns = {t: w.add_connection(t, kind, typestore=ts) for t in ("/camera/color/image_raw", "/camera/depth/image_raw")}
    try:
        for k, (c, d) in enumerate(pairs):
            t = stamps_ns[k] if stamps_ns is not None else int(c.header.stamp.sec) * 10**9 + int(c.header.stamp.nanosec)
            for topic, msg in (("/camera/color/image_raw", c), ("/camera/depth/image_raw", d)):
                if ros1:
                    msg = _to_ros1(ts, msg)
                w.write(conns[topic], t, ser(msg, kind))
    finally:
        w.close()
    return path


def _to_ros1(ts1: Any, msg: Any) -> Any:
    """The same Image in ROS1's types (its Header has a seq)."""
    T = ts1.types
    hdr = T["std_msgs/msg/Header"](seq=0, stamp=T["builtin_interfaces/msg/Time"](sec=msg.header.stamp.sec,
                                   nanosec=msg.header.stamp.nanosec), frame_id=msg.header.frame_id)
    return T["sensor_msgs/msg/Image"](header=hdr, height=msg.height, width=msg.width, encoding=msg.encoding,
                                      is_bigendian=msg.is_bigendian, step=msg.step, data=msg.data)


def ros2_typestore() -> Any:
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_HUMBLE)


# ---------------------------------------------------------------- HPT4M recordings


def write_recording(folder: Path, n: int = 3) -> Path:
    """An HPT4M recording of n make_frame_arrays frames, written by the real RecordingWriter."""
    from hpt4m.sources.recording import RecordingWriter
    from hpt4m.types import Frame, Intrinsics

    intr = Intrinsics(W, H, 50.0, 50.0, W / 2 - 0.5, H / 2 - 0.5)
    with RecordingWriter(folder, intr, fps=30.0, source="fuzz") as w:
        for i in range(n):
            c, d = make_frame_arrays(i)
            w.write(Frame(color=c, depth=d, intrinsics=intr, timestamp=i / 30, index=i))
    return folder
