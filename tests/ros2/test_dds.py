"""hpt4m.ros2.dds: ROS 2's domain choice, topic names and QoS, the interface option on real participants, and the
transform conversions."""

from __future__ import annotations

import time

import numpy as np
import pytest
from cyclonedds.qos import Policy

from hpt4m.errors import ConfigError
from hpt4m.geometry import euler_to_R, make_T
from hpt4m.ros2 import msgs as M
from hpt4m.ros2.dds import (Participant, domain_from_env, ros_qos, ros_topic, stamp_to_seconds, to_pose, to_stamp,
                            transform_matrix, transform_stamped)


def test_topic_names_have_ros2s_prefix():
    assert ros_topic("/hpt4m/thermal") == "rt/hpt4m/thermal" and ros_topic("tf") == "rt/tf"


def test_the_domain_follows_ros_domain_id(monkeypatch):
    monkeypatch.delenv("ROS_DOMAIN_ID", raising=False)
    assert domain_from_env() == 0
    monkeypatch.setenv("ROS_DOMAIN_ID", "42")
    assert domain_from_env() == 42 and domain_from_env(7) == 7  # a configured domain wins
    monkeypatch.setenv("ROS_DOMAIN_ID", "robot")
    with pytest.raises(ConfigError, match="ROS_DOMAIN_ID='robot' is not a number"):
        domain_from_env()
    monkeypatch.setenv("ROS_DOMAIN_ID", "300")
    with pytest.raises(ConfigError, match="out of ROS 2's range 0..232"):
        domain_from_env()


def test_qos_profiles_are_ros2s():
    default = ros_qos()
    assert default[Policy.History] == Policy.History.KeepLast(10)
    assert default[Policy.Durability] == Policy.Durability.Volatile
    assert isinstance(default[Policy.Reliability], Policy.Reliability.Reliable)
    static = ros_qos(transient_local=True, depth=1)
    assert static[Policy.Durability] == Policy.Durability.TransientLocal and static[Policy.History] == Policy.History.KeepLast(1)
    assert ros_qos(best_effort=True)[Policy.Reliability] == Policy.Reliability.BestEffort


def test_participants_kept_to_the_loopback_interface_talk(monkeypatch):
    monkeypatch.delenv("CYCLONEDDS_URI", raising=False)
    a, b = Participant(88, interface="lo"), Participant(88, interface="lo")
    try:
        w = a.writer("/chatter", M.String)
        r = b.reader("/chatter", M.String)
        end, got = time.monotonic() + 10, []
        while not got and time.monotonic() < end:
            w.write(M.String(data="hello"))
            time.sleep(0.05)
            got = [m.data for m in r.take(10) if isinstance(m, M.String)]
        assert got and got[0] == "hello"
    finally:
        a.close()
        b.close()


def test_a_missing_dds_config_file_is_a_clear_error(tmp_path):
    with pytest.raises(ConfigError, match="no such Cyclone DDS XML file"):
        Participant(89, config=str(tmp_path / "missing.xml"))


@pytest.mark.parametrize("seed", range(5))
def test_transforms_round_trip(seed):
    rng = np.random.default_rng(seed)
    T = make_T(euler_to_R(*rng.uniform(-3, 3, 3)), rng.uniform(-5, 5, 3))
    ts = transform_stamped(1234.5, "world", "head", T)
    assert ts.header.frame_id == "world" and ts.child_frame_id == "head"
    assert np.allclose(transform_matrix(ts.transform), T, atol=1e-12)
    assert np.allclose(transform_matrix(to_pose(T)), T, atol=1e-12)
    q = ts.transform.rotation
    assert np.isclose(q.x ** 2 + q.y ** 2 + q.z ** 2 + q.w ** 2, 1.0)


def test_stamps():
    s = to_stamp(1766000000.25)
    assert (s.sec, s.nanosec) == (1766000000, 250000000) and stamp_to_seconds(s) == 1766000000.25
    assert (to_stamp(0.999999999).sec, to_stamp(0.999999999).nanosec) == (0, 999999999)
