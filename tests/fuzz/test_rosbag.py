"""Fuzzing the ROS bag reader: sensor_msgs/Image messages with odd fields, in ROS1 and ROS2 (MCAP) bags, and
damaged bytes of valid bags."""

from __future__ import annotations

import shutil

import numpy as np
from hypothesis import strategies as st

from tests.fuzz import bases, builders
from tests.fuzz.harness import drain, fuzz_pair, mutated_bytes, scratch
from tests.helpers import H, W

ENCODINGS = ["rgb8", "bgr8", "rgba8", "bgra8", "mono8", "16UC1", "mono16", "32FC1", "yuv422", "8UC3", "", "RGB8"]
UINT32 = st.one_of(st.integers(0, 200), st.sampled_from([0, 1, W, H, 2**31 - 1, 2**32 - 1, 100_000]))


def _message_case(data) -> None:
    """A valid bag whose colour or depth messages have one to three fields changed (encoding, width, height, step,
    data length, byte order), written by rosbags as ROS1 or ROS2: only HPT4MError may come out."""
    ts = builders.ros2_typestore()
    pairs = [list(builders.valid_image_pair(ts, i, depth_encoding=data.draw(st.sampled_from(["16UC1", "32FC1"]))))
             for i in range(3)]
    for _ in range(data.draw(st.integers(1, 3))):
        k, side = data.draw(st.integers(0, 2)), data.draw(st.integers(0, 1))
        m = pairs[k][side]
        field = data.draw(st.sampled_from(["encoding", "width", "height", "step", "data", "is_bigendian"]))
        kw = dict(encoding=m.encoding, height=m.height, width=m.width, step=m.step, data=m.data,
                  is_bigendian=m.is_bigendian)
        if field == "encoding":
            kw["encoding"] = data.draw(st.one_of(st.sampled_from(ENCODINGS), st.text(max_size=8)))
        elif field == "data":
            kw["data"] = np.frombuffer(data.draw(mutated_bytes(m.data.tobytes())), np.uint8)
        elif field == "is_bigendian":
            kw["is_bigendian"] = data.draw(st.integers(0, 255))
        else:
            kw[field] = data.draw(UINT32)
        pairs[k][side] = builders.image_message(ts, m.header.stamp.sec * 10**9 + m.header.stamp.nanosec, **kw)
    ros1 = data.draw(st.booleans())
    with scratch() as d:
        drain(builders.write_bag(d / ("b.bag" if ros1 else "b2"), [tuple(p) for p in pairs], ros1=ros1))


def _bytes_case(data) -> None:
    """A valid ROS1 .bag or ROS2 .mcap with bytes changed, deleted, inserted or cut: only HPT4MError may come out."""
    ros1 = data.draw(st.booleans())
    with scratch() as d:
        if ros1:
            target = d / "b.bag"
            raw = bases.bag(True).read_bytes()
            target.write_bytes(data.draw(mutated_bytes(raw, header=data.draw(st.sampled_from([512, len(raw)])))))
        else:
            target = shutil.copytree(bases.bag(False), d / "b2")
            mcap = next(target.glob("*.mcap"))
            raw = mcap.read_bytes()
            mcap.write_bytes(data.draw(mutated_bytes(raw, header=data.draw(st.sampled_from([512, len(raw)])))))
        drain(target)


test_rosbag_messages_fuzz_quick, test_rosbag_messages_fuzz_slow = fuzz_pair(_message_case)
test_rosbag_bytes_fuzz_quick, test_rosbag_bytes_fuzz_slow = fuzz_pair(_bytes_case)
