"""The wire format, proof 1: every ROS 2 message type of hpt4m.ros2.msgs serialises (Cyclone DDS's CDR, as a
DDS writer sends it) to exactly the bytes that rosbags' CDR serialiser, which carries ROS 2 Humble's .msg
definitions, writes for the same message. Messages are filled with values that exercise CDR's alignment (odd
string lengths before 8-byte fields, empty and full sequences, nested structs in sequences)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from rosbags.typesys import Stores, get_typestore

from hpt4m.ros2 import msgs as M

TS = get_typestore(Stores.ROS2_HUMBLE)
NUMPY = {"uint8": np.uint8, "int8": np.int8, "uint16": np.uint16, "int16": np.int16, "uint32": np.uint32,
         "int32": np.int32, "uint64": np.uint64, "int64": np.int64, "float32": np.float32, "float64": np.float64}


def to_rosbags(obj, ros_type: str):
    """The same message as a rosbags object, built field by field from rosbags' own field definitions (so a
    field our type lacks, or names otherwise, fails here)."""
    _consts, fields = TS.fielddefs[ros_type]
    ours = [f.name for f in dataclasses.fields(obj)]
    assert ours == [name for name, _ in fields], f"{ros_type}: field order differs"
    kw = {}
    for name, (node, spec) in fields:
        value = getattr(obj, name)
        kw[name] = _value(value, node, spec)
    return TS.types[ros_type](**kw)


def _value(value, node, spec):
    kind = node.name
    if kind == "BASE":
        return value
    if kind == "NAME":
        return to_rosbags(value, spec)
    sub, _n = spec
    sub_node, sub_spec = sub
    if sub_node.name == "BASE" and sub_spec[0] in NUMPY:  # primitive arrays and sequences are numpy arrays there
        return np.frombuffer(value, dtype=np.uint8) if isinstance(value, bytes) else np.asarray(value, NUMPY[sub_spec[0]])
    return [_value(v, sub_node, sub_spec) for v in value]


def stamp(sec=1735084800, nanosec=123456789):
    return M.Time(sec=sec, nanosec=nanosec)


def header(frame="camera_color_optical_frame"):
    return M.Header(stamp=stamp(), frame_id=frame)


def pose():
    return M.Pose(position=M.Point(x=1.5, y=-2.25, z=0.125), orientation=M.Quaternion(x=0.1, y=-0.2, z=0.3, w=0.927))


def transform(parent="map", child="camera_link"):
    return M.TransformStamped(header=header(parent), child_frame_id=child,
                              transform=M.Transform(translation=M.Vector3(x=0.5, y=1.0, z=-1.5),
                                                    rotation=M.Quaternion(x=0.0, y=0.7071067811865476, z=0.0,
                                                                          w=0.7071067811865476)))


def marker(i: int, text: str):
    return M.Marker(header=header("map"), ns="hpt4m/ooi", id=i, type=M.MarkerConst.CUBE, action=M.MarkerConst.ADD,
                    pose=pose(), scale=M.Vector3(x=0.2, y=0.3, z=0.4), color=M.ColorRGBA(r=1.0, g=0.5, b=0.0, a=0.8),
                    lifetime=M.Duration(sec=2, nanosec=500), frame_locked=True,
                    points=[M.Point(x=1.0, y=2.0, z=3.0), M.Point(x=-1.0, y=0.0, z=0.5)],
                    colors=[M.ColorRGBA(r=0.1, g=0.2, b=0.3, a=1.0)], texture_resource="",
                    texture=M.CompressedImage(header=header(), format="png", data=bytes(range(7))),
                    uv_coordinates=[M.UVCoordinate(u=0.25, v=0.75)], text=text, mesh_resource="package://x.dae",
                    mesh_file=M.MeshFile(filename="m.stl", data=b"\x01\x02\x03"), mesh_use_embedded_materials=False)


def cloud():
    pts = np.zeros(5, dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("heat", "<f4"), ("rgb", "<u4")])
    pts["x"], pts["heat"], pts["rgb"] = np.arange(5), np.linspace(0, 1, 5), 0x00FF8000
    F = M.PointFieldConst
    fields = [M.PointField(name=n, offset=o, datatype=t, count=1) for n, o, t in
              (("x", 0, F.FLOAT32), ("y", 4, F.FLOAT32), ("z", 8, F.FLOAT32), ("heat", 12, F.FLOAT32), ("rgb", 16, F.UINT32))]
    return M.PointCloud2(header=header("map"), height=1, width=5, fields=fields, is_bigendian=False, point_step=20,
                         row_step=100, data=pts.tobytes(), is_dense=True)


MESSAGES = {
    "builtin_interfaces/msg/Time": [M.Time(), stamp()],
    "builtin_interfaces/msg/Duration": [M.Duration(sec=-3, nanosec=7)],
    "std_msgs/msg/Header": [M.Header(), header(), header("x")],
    "std_msgs/msg/String": [M.String(), M.String(data='{"type": "alert", "text": "2 left"}'), M.String(data="é")],
    "std_msgs/msg/ColorRGBA": [M.ColorRGBA(r=0.1, g=0.2, b=0.3, a=0.4)],
    "geometry_msgs/msg/Point": [M.Point(x=1.0, y=-2.0, z=3.5)],
    "geometry_msgs/msg/Quaternion": [M.Quaternion(), M.Quaternion(x=0.5, y=0.5, z=0.5, w=0.5)],
    "geometry_msgs/msg/Pose": [pose()],
    "geometry_msgs/msg/PoseStamped": [M.PoseStamped(header=header("map"), pose=pose()),
                                      M.PoseStamped(header=header("odd"), pose=pose())],  # 3-char frame: padding
    "geometry_msgs/msg/Vector3": [M.Vector3(x=1e-9, y=1e9, z=-0.0)],
    "geometry_msgs/msg/Transform": [transform().transform],
    "geometry_msgs/msg/TransformStamped": [transform(), transform("w", "hd")],
    "tf2_msgs/msg/TFMessage": [M.TFMessage(), M.TFMessage(transforms=[transform(), transform("camera_link", "head")])],
    "sensor_msgs/msg/RegionOfInterest": [M.RegionOfInterest(x_offset=1, y_offset=2, height=3, width=4, do_rectify=True)],
    "sensor_msgs/msg/Image": [
        M.Image(header=header(), height=2, width=3, encoding="rgb8", is_bigendian=0, step=9, data=bytes(range(18))),
        M.Image(header=header(), height=1, width=3, encoding="16UC1", is_bigendian=0, step=6,
                data=np.array([0, 1000, 65535], "<u2").tobytes())],
    "sensor_msgs/msg/CameraInfo": [M.CameraInfo(
        header=header(), height=480, width=640, distortion_model="plumb_bob", d=[0.1, -0.2, 0.0, 0.0, 0.01],
        k=[525.0, 0, 319.5, 0, 525.0, 239.5, 0, 0, 1], r=[1.0, 0, 0, 0, 1, 0, 0, 0, 1],
        p=[525.0, 0, 319.5, 0, 0, 525.0, 239.5, 0, 0, 0, 1, 0], binning_x=1, binning_y=2,
        roi=M.RegionOfInterest(x_offset=10, width=20, do_rectify=True))],
    "sensor_msgs/msg/PointField": [M.PointField(name="rgb", offset=16, datatype=M.PointFieldConst.UINT32, count=1)],
    "sensor_msgs/msg/PointCloud2": [M.PointCloud2(), cloud()],
    "sensor_msgs/msg/CompressedImage": [M.CompressedImage(header=header(), format="jpeg", data=b"\xff\xd8\xff")],
    "visualization_msgs/msg/UVCoordinate": [M.UVCoordinate(u=0.5, v=1.0)],
    "visualization_msgs/msg/MeshFile": [M.MeshFile(filename="a", data=b"")],
    "visualization_msgs/msg/Marker": [M.Marker(), marker(3, "bottle #1")],
    "visualization_msgs/msg/MarkerArray": [M.MarkerArray(), M.MarkerArray(markers=[marker(1, "a"), marker(2, "cup #2")])],
}


def test_every_type_is_covered():
    assert set(MESSAGES) == set(M.ROS_TYPES)


@pytest.mark.parametrize("ros_type", sorted(MESSAGES))
def test_cdr_bytes_equal_rosbags(ros_type):
    cls = M.ROS_TYPES[ros_type]
    for msg in MESSAGES[ros_type]:
        assert isinstance(msg, cls)
        ours = msg.serialize()
        theirs = bytes(TS.serialize_cdr(to_rosbags(msg, ros_type), ros_type))
        assert ours == theirs, f"{ros_type}: {ours.hex()} != {theirs.hex()}"
        # and back: rosbags' bytes decode with our type to a message that writes the same bytes (float32 fields
        # come back as the float32 value, so compare the bytes, not the Python floats)
        back = cls.deserialize(theirs)
        assert back.serialize() == theirs


@pytest.mark.parametrize("ros_type", sorted(MESSAGES))
def test_dds_type_names_follow_ros2(ros_type):
    pkg, _msg, name = ros_type.split("/")
    assert M.ROS_TYPES[ros_type].__idl_typename__ == f"{pkg}::msg::dds_::{name}_"
