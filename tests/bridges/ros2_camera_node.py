"""A ROS 2 camera node of its own, for the two-process round trip (test_ros2_roundtrip.py): its own DDS participant
publishes a source's frames as sensor_msgs/Image (rgb8 colour, 32FC1 depth: lossless), CameraInfo, /tf
(world -> camera_link) and /tf_static (camera_link -> optical frame), the realsense2_camera layout; and it
subscribes to HPT4M's /tf (world -> camera, camera -> head) and /hpt4m/head_pose. Frames go in lock step: frame i is sent (again every second
until) HPT4M's /tf for its stamp comes back, so no frame is lost on the best-effort image topics. Writes what it
received to OUT (JSON).

    python ros2_camera_node.py DOMAIN SOURCE FRAMES OUT [WIDTH HEIGHT]
"""

import json
import sys
import time

import numpy as np

from hpt4m.geometry import invert_T
from hpt4m.ros2 import msgs as M
from hpt4m.ros2.dds import Participant, stamp_to_seconds, to_stamp, transform_stamped
from hpt4m.sources import open_source
from hpt4m.sources.tf import T_BODY_OPTICAL

BASE = 1_766_000_000.0  # the camera's clock at frame 0 (a ROS time, seconds)
COLOR, DEPTH, INFO = "/camera/color/image_raw", "/camera/aligned_depth_to_color/image_raw", "/camera/color/camera_info"
OPTICAL, LINK, WORLD = "camera_color_optical_frame", "camera_link", "map"


def messages(frame, intr):
    t = BASE + frame.timestamp
    h, w = frame.depth.shape
    hdr = M.Header(stamp=to_stamp(t), frame_id=OPTICAL)
    color = M.Image(header=hdr, height=h, width=w, encoding="rgb8", is_bigendian=0, step=3 * w,
                    data=np.ascontiguousarray(frame.color).tobytes())
    depth = M.Image(header=hdr, height=h, width=w, encoding="32FC1", is_bigendian=0, step=4 * w,
                    data=frame.depth.astype("<f4").tobytes())
    info = M.CameraInfo(header=hdr, height=intr.height, width=intr.width, distortion_model="plumb_bob",
                        d=[0.0] * 5, k=[float(v) for v in intr.K.reshape(-1)], r=[1.0, 0, 0, 0, 1, 0, 0, 0, 1],
                        p=[float(v) for v in np.hstack([intr.K, np.zeros((3, 1))]).reshape(-1)])
    T_world_link = np.asarray(frame.T_world_camera) @ invert_T(T_BODY_OPTICAL)
    tf = M.TFMessage(transforms=[transform_stamped(t, WORLD, LINK, T_world_link)])
    return t, color, depth, info, tf


def main(domain, uri, frames, out, width=None, height=None):
    node = Participant(int(domain))
    w = {name: node.writer(name, ty) for name, ty in ((COLOR, M.Image), (DEPTH, M.Image), (INFO, M.CameraInfo),
                                                      ("/tf", M.TFMessage))}
    static = node.writer("/tf_static", M.TFMessage, transient_local=True, depth=1)
    static.write(M.TFMessage(transforms=[transform_stamped(BASE, LINK, OPTICAL, T_BODY_OPTICAL)]))
    tf_in = node.reader("/tf", M.TFMessage, depth=100)
    pose_in = node.reader("/hpt4m/head_pose", M.PoseStamped, depth=100)
    opts = {"width": int(width), "height": int(height)} if width else {}
    src = open_source(uri, **opts)
    got = {"poses": {}, "tf": {}, "head_tf": {}, "latency_ms": [], "sent": [], "resent": 0}
    hpt4m_tf = set()

    def take():
        for m in tf_in.take(100):
            if isinstance(m, M.TFMessage):
                for ts in m.transforms:
                    if ts.child_frame_id not in ("hpt4m_camera", "hpt4m_head"):
                        continue  # our own /tf
                    s = round(stamp_to_seconds(ts.header.stamp), 4)
                    tr, q = ts.transform.translation, ts.transform.rotation
                    row = [ts.child_frame_id, tr.x, tr.y, tr.z, q.x, q.y, q.z, q.w]
                    if ts.child_frame_id == "hpt4m_camera":  # world -> camera: every frame
                        hpt4m_tf.add(s)
                        got["tf"][str(s)] = row
                    else:  # camera -> head: the head pose in the camera frame, as frames.csv has it
                        got["head_tf"][str(s)] = row
        for m in pose_in.take(100):
            if isinstance(m, M.PoseStamped):
                got["latency_ms"].append((time.time_ns() - m.sample_info.source_timestamp) / 1e6)
                p, q = m.pose.position, m.pose.orientation
                got["poses"][str(round(stamp_to_seconds(m.header.stamp), 4))] = [p.x, p.y, p.z, q.x, q.y, q.z, q.w]

    for _ in range(int(frames)):
        frame = src.read()
        if frame is None:
            break
        t, color, depth, info, tf = messages(frame, src.intrinsics)
        key = round(t, 4)
        got["sent"].append(key)
        deadline = time.monotonic() + 120.0
        while time.monotonic() < deadline:
            for writer, msg in ((w["/tf"], tf), (w[INFO], info), (w[DEPTH], depth), (w[COLOR], color)):
                writer.write(msg)
            resend = time.monotonic() + 1.0
            while time.monotonic() < resend and key not in hpt4m_tf:
                time.sleep(0.003)
                take()
            if key in hpt4m_tf:
                break
            got["resent"] += 1
    end = time.monotonic() + 1.0
    while time.monotonic() < end:
        take()
        time.sleep(0.01)
    src.close()
    with open(out, "w") as f:
        json.dump(got, f)
    node.close()


if __name__ == "__main__":
    main(*sys.argv[1:])
