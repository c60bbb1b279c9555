"""ROS 2 messages as Cyclone DDS types: what a ROS 2 node on rmw_cyclonedds_cpp puts on the wire.

Each class is the IDL struct that ROS 2's rosidl generates for a .msg file (ROS 2 Humble's definitions): the same
fields in the same order with the same types, named `pkg::msg::dds_::Type_` (the ROS 2 DDS naming convention).
tests/bridges/test_ros2_cdr.py checks byte for byte that each serialises as rosbags' CDR serialiser writes it.

A uint8[] field (Image.data, PointCloud2.data) is sequence[uint8]: give it bytes; a received one is a list of ints
(`bytes(msg.data)` turns it back). cyclonedds's `bytes` field type writes the same wire layout faster but has no
XTypes type object, which a DDS topic needs, so it cannot be used. A bool is `bool` (CDR: one octet).
Constants of a .msg (Marker.CUBE, PointField.FLOAT32) are class attributes of the type's module-level holder
(IDL constants are not part of a struct).

No `from __future__ import annotations` here: cyclonedds resolves the field annotations as objects.
"""


from dataclasses import dataclass, field
from typing import Dict

from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import array, float32, float64, int32, sequence, uint8, uint32

__all__ = ["Time", "Duration", "Header", "String", "ColorRGBA", "Point", "Quaternion", "Pose", "PoseStamped",
           "Vector3", "Transform", "TransformStamped", "TFMessage", "RegionOfInterest", "Image", "CameraInfo",
           "PointField", "PointCloud2", "CompressedImage", "UVCoordinate", "MeshFile", "Marker", "MarkerArray",
           "MarkerConst", "PointFieldConst", "ROS_TYPES", "dds_type_name"]


def dds_type_name(ros_type: str) -> str:
    """'sensor_msgs/msg/Image' -> 'sensor_msgs::msg::dds_::Image_' (ROS 2's DDS type name)."""
    pkg, kind, name = ros_type.split("/")
    return f"{pkg}::{kind}::dds_::{name}_"


# ---------------------------------------------------------------- builtin_interfaces, std_msgs


@dataclass
class Time(IdlStruct, typename=dds_type_name("builtin_interfaces/msg/Time")):
    sec: int32 = 0
    nanosec: uint32 = 0


@dataclass
class Duration(IdlStruct, typename=dds_type_name("builtin_interfaces/msg/Duration")):
    sec: int32 = 0
    nanosec: uint32 = 0


@dataclass
class Header(IdlStruct, typename=dds_type_name("std_msgs/msg/Header")):
    stamp: Time = field(default_factory=Time)
    frame_id: str = ""


@dataclass
class String(IdlStruct, typename=dds_type_name("std_msgs/msg/String")):
    data: str = ""


@dataclass
class ColorRGBA(IdlStruct, typename=dds_type_name("std_msgs/msg/ColorRGBA")):
    r: float32 = 0.0
    g: float32 = 0.0
    b: float32 = 0.0
    a: float32 = 0.0


# ---------------------------------------------------------------- geometry_msgs, tf2_msgs


@dataclass
class Point(IdlStruct, typename=dds_type_name("geometry_msgs/msg/Point")):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
class Quaternion(IdlStruct, typename=dds_type_name("geometry_msgs/msg/Quaternion")):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0
    w: float64 = 1.0  # the .msg's own default


@dataclass
class Pose(IdlStruct, typename=dds_type_name("geometry_msgs/msg/Pose")):
    position: Point = field(default_factory=Point)
    orientation: Quaternion = field(default_factory=Quaternion)


@dataclass
class PoseStamped(IdlStruct, typename=dds_type_name("geometry_msgs/msg/PoseStamped")):
    header: Header = field(default_factory=Header)
    pose: Pose = field(default_factory=Pose)


@dataclass
class Vector3(IdlStruct, typename=dds_type_name("geometry_msgs/msg/Vector3")):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
class Transform(IdlStruct, typename=dds_type_name("geometry_msgs/msg/Transform")):
    translation: Vector3 = field(default_factory=Vector3)
    rotation: Quaternion = field(default_factory=Quaternion)


@dataclass
class TransformStamped(IdlStruct, typename=dds_type_name("geometry_msgs/msg/TransformStamped")):
    header: Header = field(default_factory=Header)
    child_frame_id: str = ""
    transform: Transform = field(default_factory=Transform)


@dataclass
class TFMessage(IdlStruct, typename=dds_type_name("tf2_msgs/msg/TFMessage")):
    transforms: sequence[TransformStamped] = field(default_factory=list)


# ---------------------------------------------------------------- sensor_msgs


@dataclass
class RegionOfInterest(IdlStruct, typename=dds_type_name("sensor_msgs/msg/RegionOfInterest")):
    x_offset: uint32 = 0
    y_offset: uint32 = 0
    height: uint32 = 0
    width: uint32 = 0
    do_rectify: bool = False


@dataclass
class Image(IdlStruct, typename=dds_type_name("sensor_msgs/msg/Image")):
    header: Header = field(default_factory=Header)
    height: uint32 = 0
    width: uint32 = 0
    encoding: str = ""
    is_bigendian: uint8 = 0
    step: uint32 = 0
    data: sequence[uint8] = b""  # uint8[]: give bytes (read back as a list of ints)


@dataclass
class CameraInfo(IdlStruct, typename=dds_type_name("sensor_msgs/msg/CameraInfo")):
    header: Header = field(default_factory=Header)
    height: uint32 = 0
    width: uint32 = 0
    distortion_model: str = ""
    d: sequence[float64] = field(default_factory=list)
    k: array[float64, 9] = field(default_factory=lambda: [0.0] * 9)
    r: array[float64, 9] = field(default_factory=lambda: [0.0] * 9)
    p: array[float64, 12] = field(default_factory=lambda: [0.0] * 12)
    binning_x: uint32 = 0
    binning_y: uint32 = 0
    roi: RegionOfInterest = field(default_factory=RegionOfInterest)


class PointFieldConst:
    """sensor_msgs/PointField's datatype constants."""
    INT8, UINT8, INT16, UINT16, INT32, UINT32, FLOAT32, FLOAT64 = 1, 2, 3, 4, 5, 6, 7, 8


@dataclass
class PointField(IdlStruct, typename=dds_type_name("sensor_msgs/msg/PointField")):
    name: str = ""
    offset: uint32 = 0
    datatype: uint8 = 0
    count: uint32 = 0


@dataclass
class PointCloud2(IdlStruct, typename=dds_type_name("sensor_msgs/msg/PointCloud2")):
    header: Header = field(default_factory=Header)
    height: uint32 = 0
    width: uint32 = 0
    fields: sequence[PointField] = field(default_factory=list)
    is_bigendian: bool = False
    point_step: uint32 = 0
    row_step: uint32 = 0
    data: sequence[uint8] = b""  # uint8[]: give bytes (read back as a list of ints)
    is_dense: bool = False


@dataclass
class CompressedImage(IdlStruct, typename=dds_type_name("sensor_msgs/msg/CompressedImage")):
    header: Header = field(default_factory=Header)
    format: str = ""
    data: sequence[uint8] = b""  # uint8[]: give bytes (read back as a list of ints)


# ---------------------------------------------------------------- visualization_msgs


@dataclass
class UVCoordinate(IdlStruct, typename=dds_type_name("visualization_msgs/msg/UVCoordinate")):
    u: float32 = 0.0
    v: float32 = 0.0


@dataclass
class MeshFile(IdlStruct, typename=dds_type_name("visualization_msgs/msg/MeshFile")):
    filename: str = ""
    data: sequence[uint8] = b""  # uint8[]: give bytes (read back as a list of ints)


class MarkerConst:
    """visualization_msgs/Marker's type and action constants."""
    ARROW, CUBE, SPHERE, CYLINDER, LINE_STRIP, LINE_LIST, CUBE_LIST, SPHERE_LIST, POINTS, TEXT_VIEW_FACING, \
        MESH_RESOURCE, TRIANGLE_LIST = range(12)
    ADD, MODIFY, DELETE, DELETEALL = 0, 0, 2, 3


@dataclass
class Marker(IdlStruct, typename=dds_type_name("visualization_msgs/msg/Marker")):
    header: Header = field(default_factory=Header)
    ns: str = ""
    id: int32 = 0
    type: int32 = 0
    action: int32 = 0
    pose: Pose = field(default_factory=Pose)
    scale: Vector3 = field(default_factory=Vector3)
    color: ColorRGBA = field(default_factory=ColorRGBA)
    lifetime: Duration = field(default_factory=Duration)
    frame_locked: bool = False
    points: sequence[Point] = field(default_factory=list)
    colors: sequence[ColorRGBA] = field(default_factory=list)
    texture_resource: str = ""
    texture: CompressedImage = field(default_factory=CompressedImage)
    uv_coordinates: sequence[UVCoordinate] = field(default_factory=list)
    text: str = ""
    mesh_resource: str = ""
    mesh_file: MeshFile = field(default_factory=MeshFile)
    mesh_use_embedded_materials: bool = False


@dataclass
class MarkerArray(IdlStruct, typename=dds_type_name("visualization_msgs/msg/MarkerArray")):
    markers: sequence[Marker] = field(default_factory=list)


# ROS type name -> DDS type, for every message above
ROS_TYPES: Dict[str, type] = {
    f"{pkg}/msg/{cls.__name__}": cls for pkg, classes in (
        ("builtin_interfaces", (Time, Duration)),
        ("std_msgs", (Header, String, ColorRGBA)),
        ("geometry_msgs", (Point, Quaternion, Pose, PoseStamped, Vector3, Transform, TransformStamped)),
        ("tf2_msgs", (TFMessage,)),
        ("sensor_msgs", (RegionOfInterest, Image, CameraInfo, PointField, PointCloud2, CompressedImage)),
        ("visualization_msgs", (UVCoordinate, MeshFile, Marker, MarkerArray)))
    for cls in classes}
