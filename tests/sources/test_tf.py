"""The camera pose from a bag's tf tree: real ROS bags written with rosbags, with /tf, /tf_static and pose topics."""

import numpy as np
import pytest

from hpt4m_app.cli import main
from hpt4m.errors import SourceError
from hpt4m.geometry import euler_to_R, invert_T, make_T, quat_to_R, R_to_quat, rotation_angle
from hpt4m.sources import open_source
from hpt4m.sources.rosbag import Rosbag2Writer
from hpt4m.sources.tf import T_BODY_OPTICAL, TransformError, TransformTree
from hpt4m.types import Frame, Intrinsics

from .conftest import H, W, make_frame_arrays

INTR = Intrinsics(W, H, 50.0, 51.0, 31.5, 23.5)
T0 = 100.0  # bag clock at the first image, seconds
OPTICAL = "camera_color_optical_frame"
# the camera's mount on the robot: 0.2 m forward, 1.1 m up, pitched 10 degrees down
T_BASE_LINK = make_T(euler_to_R(0.0, np.radians(10.0)), [0.2, 0.0, 1.1])


def robot_pose(t: float) -> np.ndarray:
    """T_odom_base: driving along x at 0.3 m/s while turning at 0.2 rad/s (relative time t)."""
    return make_T(euler_to_R(0.2 * t), [0.3 * t, 0.05 * t * t, 0.0])


def true_camera(t: float) -> np.ndarray:
    return robot_pose(t) @ T_BASE_LINK @ T_BODY_OPTICAL


def _stamp(T, t):
    return T["builtin_interfaces/msg/Time"](sec=int(t), nanosec=int(round((t - int(t)) * 1e9)))


def _header(G, t, frame_id):
    kw = {"seq": 0} if "seq" in G["std_msgs/msg/Header"].__dataclass_fields__ else {}  # ROS1 headers have a seq
    return G["std_msgs/msg/Header"](stamp=_stamp(G, t), frame_id=frame_id, **kw)


def _tfs(G, parent, child, t, M):
    w, x, y, z = R_to_quat(M[:3, :3])
    return G["geometry_msgs/msg/TransformStamped"](
        header=_header(G, t, parent), child_frame_id=child,
        transform=G["geometry_msgs/msg/Transform"](
            translation=G["geometry_msgs/msg/Vector3"](x=M[0, 3], y=M[1, 3], z=M[2, 3]),
            rotation=G["geometry_msgs/msg/Quaternion"](x=x, y=y, z=z, w=w)))


def write_tf_bag(path, *, n=12, pose="tf", gap=None, ros1=False):
    """Images at 30 Hz (frame_id OPTICAL); robot pose at 10 Hz as /tf odom->base_link (pose="tf"), nav_msgs/Odometry
    (pose="odom") or PoseStamped on /robot/pose (pose="posestamped"); /tf_static base_link->camera_link->OPTICAL.
    gap=(a, b): no robot pose between relative times a and b."""
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    if ros1:  # Noetic's store lacks tf2_msgs: register it from its message definition
        from rosbags.typesys import get_types_from_msg

        ts.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms", "tf2_msgs/msg/TFMessage"))
    G = ts.types
    if ros1:
        from rosbags.rosbag1 import Writer

        w = Writer(path)
    else:
        from rosbags.rosbag2 import StoragePlugin, Writer

        w = Writer(path, version=8, storage_plugin=StoragePlugin.MCAP)
    w.open()
    ser = ts.serialize_ros1 if ros1 else ts.serialize_cdr
    img = "sensor_msgs/msg/Image"
    cc = w.add_connection("/camera/color/image_raw", img, typestore=ts)
    dc = w.add_connection("/camera/depth/image_raw", img, typestore=ts)
    tf = w.add_connection("/tf", "tf2_msgs/msg/TFMessage", typestore=ts)
    st = w.add_connection("/tf_static", "tf2_msgs/msg/TFMessage", typestore=ts)
    child = "base_link" if pose != "posestamped" else "robot/pose"
    static = [_tfs(G, child, "camera_link", T0, T_BASE_LINK), _tfs(G, "camera_link", OPTICAL, T0, T_BODY_OPTICAL)]
    w.write(st, int(T0 * 1e9) - 1000, ser(G["tf2_msgs/msg/TFMessage"](transforms=static), "tf2_msgs/msg/TFMessage"))
    if pose == "odom":
        pc = w.add_connection("/odom", "nav_msgs/msg/Odometry", typestore=ts)
    elif pose == "posestamped":
        pc = w.add_connection("/robot/pose", "geometry_msgs/msg/PoseStamped", typestore=ts)
    dur = (n - 1) / 30
    for k in range(int(dur * 10) + 2):  # 10 Hz, covering every image
        t = k / 10
        if gap and gap[0] < t < gap[1]:
            continue
        M = robot_pose(t)
        hdr = _header(G, T0 + t, "odom")
        if pose == "tf":
            w.write(tf, int((T0 + t) * 1e9), ser(G["tf2_msgs/msg/TFMessage"](transforms=[_tfs(G, "odom", "base_link", T0 + t, M)]),
                                                 "tf2_msgs/msg/TFMessage"))
            continue
        qw, qx, qy, qz = R_to_quat(M[:3, :3])
        p = G["geometry_msgs/msg/Pose"](position=G["geometry_msgs/msg/Point"](x=M[0, 3], y=M[1, 3], z=M[2, 3]),
                                        orientation=G["geometry_msgs/msg/Quaternion"](x=qx, y=qy, z=qz, w=qw))
        if pose == "odom":
            zero = G["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
            msg = G["nav_msgs/msg/Odometry"](
                header=hdr, child_frame_id="base_link",
                pose=G["geometry_msgs/msg/PoseWithCovariance"](pose=p, covariance=np.zeros(36)),
                twist=G["geometry_msgs/msg/TwistWithCovariance"](twist=G["geometry_msgs/msg/Twist"](linear=zero, angular=zero),
                                                                 covariance=np.zeros(36)))
        else:
            msg = G["geometry_msgs/msg/PoseStamped"](header=hdr, pose=p)
        w.write(pc, int((T0 + t) * 1e9), ser(msg, msg.__msgtype__))
    for i in range(n):
        t = T0 + i / 30
        hdr = _header(G, t, OPTICAL)
        c, d = make_frame_arrays(i)
        dm = np.rint(d * 1000).astype("<u2")
        w.write(cc, int(t * 1e9), ser(G[img](header=hdr, height=H, width=W, encoding="rgb8", is_bigendian=0, step=W * 3,
                                              data=c.reshape(-1)), img))
        w.write(dc, int(t * 1e9), ser(G[img](header=hdr, height=H, width=W, encoding="16UC1", is_bigendian=0, step=W * 2,
                                              data=np.frombuffer(dm.tobytes(), np.uint8)), img))
    w.close()
    return path


def _pose_error(T, M):
    return float(np.linalg.norm(T[:3, 3] - M[:3, 3])), float(np.degrees(rotation_angle(T[:3, :3], M[:3, :3])))


@pytest.mark.parametrize("pose, ros1", [("tf", False), ("odom", False), ("posestamped", False), ("tf", True)])
def test_camera_pose_from_tf_chain_interpolated(tmp_path, pose, ros1):
    bag = write_tf_bag(tmp_path / ("a.bag" if ros1 else "b"), pose=pose, ros1=ros1)
    with open_source(bag) as src:
        info = src.info()
        frames = list(src)
    assert info["world_frame"] == "odom" and info["camera_frame"] == OPTICAL and "moving" in info["camera_pose"]
    assert len(frames) == 12
    worst = 0.0
    for f in frames:
        pos, ang = _pose_error(f.T_world_camera, true_camera(f.timestamp))
        worst = max(worst, pos)
        # samples are 0.1 s apart on a curved path; interpolation stays within a few millimetres, a fraction of a degree
        assert pos < 0.004 and ang < 0.3
    # images between samples differ from the nearest sample's pose: interpolation, not nearest-neighbour
    nearest = robot_pose(round(frames[1].timestamp, 1)) @ T_BASE_LINK @ T_BODY_OPTICAL
    assert np.linalg.norm(nearest[:3, 3] - frames[1].T_world_camera[:3, 3]) > 0.005


def test_camera_frame_option_body_frame_is_turned(tmp_path):
    bag = write_tf_bag(tmp_path / "b")
    with open_source(bag, camera_frame="camera_link", world_frame="base_link") as src:
        f = src.read()
        assert "body" in src.info()["camera_pose"] and "static" in src.info()["camera_pose"]
    # camera_link is a body frame: its pose turned to OpenCV axes is the optical frame's pose in base_link
    assert np.allclose(f.T_world_camera, T_BASE_LINK @ T_BODY_OPTICAL, atol=1e-6)


def test_missing_frame_and_gap_errors(tmp_path):
    bag = write_tf_bag(tmp_path / "b")
    with pytest.raises(SourceError, match="--camera-frame 'lidar' is not in the bag's tf tree; frames: base_link"):
        open_source(bag, camera_frame="lidar")
    with pytest.raises(SourceError, match="--world-frame 'map' is not in the bag's tf tree"):
        open_source(bag, world_frame="map")
    # a gap in the robot's pose: the frames inside it are skipped with the reason, the others keep their pose
    gapped = write_tf_bag(tmp_path / "g", n=30, gap=(0.25, 0.85))
    with open_source(gapped) as src:
        got = list(src)
        skipped = src.skipped
    assert skipped and all("gap of 0.700 s" in why for _, why in skipped)
    assert all(0.2 < i / 30 < 0.9 for i, _ in skipped)
    assert len(got) + len(skipped) == 30
    assert all(_pose_error(f.T_world_camera, true_camera(f.timestamp))[0] < 0.004 for f in got)


def test_tree_lookup_static_dynamic_and_errors():
    tree = TransformTree(tolerance=0.01, max_gap=1.0)
    q = R_to_quat(euler_to_R(np.pi / 2))
    tree.add("/world", "a", 0.0, (1, 0, 0), (1, 0, 0, 0), static=True)
    tree.add("a", "b", 0.0, (0, 0, 0), (1, 0, 0, 0))
    tree.add("a", "b", 1.0, (2, 0, 0), q)
    tree.add("world", "c", 0.0, (0, 5, 0), (1, 0, 0, 0), static=True)
    T = tree.lookup("world", "b", 0.5)  # halfway: 1 m along, 45 degrees of yaw
    assert np.allclose(T[:3, 3], [2, 0, 0]) and np.isclose(np.degrees(rotation_angle(T[:3, :3], np.eye(3))), 45.0)
    T_c_b = tree.lookup("c", "b", 0.5)  # across branches through the common root
    assert np.allclose(T_c_b, invert_T(tree.lookup("world", "c", 0.5)) @ T)
    assert tree.roots() == ["world"] and tree.is_static("c") and not tree.is_static("b")
    with pytest.raises(TransformError, match="no transform at t=1.500 s; its samples span 0.000..1.000 s"):
        tree.lookup("world", "b", 1.5)
    with pytest.raises(TransformError, match="frame 'd' is not in the tree"):
        tree.lookup("world", "d", 0.5)
    tree.add("other", "e", 0.0, (0, 0, 0), (1, 0, 0, 0), static=True)
    with pytest.raises(TransformError, match="different trees"):
        tree.lookup("world", "e", 0.0)
    with pytest.raises(SourceError, match="two parents"):
        tree.add("c", "b", 2.0, (0, 0, 0), (1, 0, 0, 0))


def test_writer_tf_round_trip_and_info_cli(tmp_path, capsys):
    poses = [true_camera(i / 30) for i in range(5)]
    out = tmp_path / "rec"
    with Rosbag2Writer(out, INTR) as w:
        for i in range(5):
            c, d = make_frame_arrays(i)
            w.write(Frame(color=c, depth=d, intrinsics=INTR, timestamp=1.0 + i / 30, index=i, T_world_camera=poses[i]))
    with open_source(out) as src:
        got = [f.T_world_camera for f in src]
    assert all(np.allclose(a, b, atol=1e-6) for a, b in zip(got, poses))
    assert main(["info", str(out)]) == 0
    text = capsys.readouterr().out
    assert "tf_frames: camera_color_optical_frame, camera_link, map" in text and "world_frame: map" in text
    assert main(["info", str(out), "--world-frame", "camera_link"]) == 0
    assert "world_frame: camera_link" in capsys.readouterr().out
    assert main(["info", str(out), "--camera-frame", "base"]) != 0
    assert "'base' is not in the bag's tf tree" in capsys.readouterr().err
