"""Fault matrix: NaN, inf and negative depth (a 32FC1 bag, a bad driver) become holes counted in the frame's
report; timestamps that go back or jump 10 s ahead are reported, the map's clock never runs backwards and the
thermal step clamps to thermal.max_dt."""

from __future__ import annotations

import json

import numpy as np

from hpt4m import Engine
from hpt4m.config import Config
from hpt4m.sources import open_source
from hpt4m.types import Frame, GroundTruth
from tests.fuzz import builders
from tests.helpers import H, W, make_frame_arrays
from tests.thermal.thermal_scenes import head_looking_at, wall_frame


def test_nan_inf_and_negative_depth_from_a_32fc1_bag_are_counted_holes(tmp_path):
    ts = builders.ros2_typestore()
    pairs = []
    for i in range(3):
        _, d = make_frame_arrays(i)
        d[10, :] = np.nan  # a row of NaN (no return, as the ROS driver writes it)
        d[11, :8] = np.inf
        d[12, :4] = -1.0  # a bad driver
        pairs.append(builders.valid_image_pair(ts, i, depth_encoding="32FC1", depth=d))
    bag = builders.write_bag(tmp_path / "b2", pairs)
    with open_source(bag) as src:
        frames = list(src)
    assert len(frames) == 3
    for f in frames:
        assert f.depth_invalid == W + 8 + 4
        assert np.all(np.isfinite(f.depth)) and f.depth.min() >= 0.0
        assert np.all(f.depth[10] == 0) and np.all(f.depth[11, :8] == 0) and np.all(f.depth[12, :4] == 0)
        assert f.depth[20, 20] > 0  # valid depth kept
    res = Engine(Config()).step(frames[0])
    assert f"{W + 8 + 4} depth pixels were NaN, infinite or negative: treated as holes" in res.notes


def test_a_frame_of_clean_depth_has_no_note():
    c, d = make_frame_arrays(0)
    f = Frame(color=c, depth=d, intrinsics=builders_intr(), timestamp=0.0, index=0)
    assert f.depth_invalid == 0
    assert Engine(Config()).step(f).notes == []


def builders_intr():
    from hpt4m.types import Intrinsics

    return Intrinsics(W, H, 50.0, 50.0, W / 2 - 0.5, H / 2 - 0.5)


def _truth_engine() -> Engine:
    cfg = Config()
    cfg.thermal.pose = "truth"
    return Engine(cfg)


def _looking_frame(t: float, i: int) -> Frame:
    f = wall_frame(t, i, box=(280, 200, 360, 280, 2.5))
    f.truth = GroundTruth(T_camera_head=head_looking_at([0.0, 0.0, 1.0], [0.0, 0.0, 2.5]), T_world_camera=np.eye(4))
    return f


def test_timestamps_going_back_and_jumping_ahead_are_reported_and_the_clock_holds():
    eng = _truth_engine()
    times = [0.0, 1 / 30, 2 / 30, 3 / 30, 0.02, 0.05, 10.05, 10.05 + 1 / 30]  # back 0.08 s, then 10 s ahead
    clocks, notes = [], []
    for i, t in enumerate(times):
        res = eng.step(_looking_frame(t, i))
        clocks.append(eng.thermal.clock)
        notes.append(res.notes)
    assert all(b >= a for a, b in zip(clocks, clocks[1:])), clocks  # never backwards
    assert notes[4] == ["timestamp went back 0.080 s: the map's clock held (no heating or cooling this frame)"]
    assert clocks[4] == clocks[3] and clocks[5] == clocks[4] + np.float64(0.05 - 0.02)
    assert notes[6] == ["timestamp jumped 10.000 s ahead: the map heated and cooled 0.200 s only (thermal.max_dt)"]
    assert np.isclose(clocks[6] - clocks[5], 10.0)  # what was seen before the jump is that old
    assert all(n == [] for k, n in enumerate(notes) if k not in (4, 6))


def test_the_thermal_step_clamps_to_max_dt_and_holds_on_a_step_back():
    from hpt4m.thermal import ThermalMap

    m = ThermalMap(Config().thermal, Config().camera)
    T = head_looking_at([0.0, 0.0, 1.0], [0.0, 0.0, 2.5])
    f = _looking_frame(0.0, 0)
    u = [m.update(f, T, t=t) for t in (0.0, 0.1, 10.1, 5.0, 5.1)]
    assert [round(x.dt, 6) for x in u] == [0.0, 0.1, 0.2, 0.0, 0.1]
    assert u[2].clock_note.startswith("timestamp jumped 10.000 s ahead") and u[3].clock_note.startswith("timestamp went back 5.100 s")
    assert m.clock == 10.2  # 0 -> 0.1 -> 10.1, held at the step back, then +0.1


def test_a_bag_whose_clock_jumps_10_s_is_reported_frame_by_frame(tmp_path):
    ts = builders.ros2_typestore()
    pairs = [builders.valid_image_pair(ts, i) for i in range(4)]
    stamps = [10**9, 10**9 + 33_333_333, 11 * 10**9 + 33_333_333, 11 * 10**9 + 66_666_666]
    bag = builders.write_bag(tmp_path / "b2", pairs, stamps_ns=stamps)
    eng = _truth_engine()
    with open_source(bag) as src:
        notes = [eng.step(f).notes for f in src]
    assert notes[2] == ["timestamp jumped 10.000 s ahead: the map heated and cooled 0.200 s only (thermal.max_dt)"]
    assert notes[0] == notes[1] == notes[3] == []


def test_the_session_tells_the_user_in_its_events_log(tmp_path):
    """Through the workbench's session (serve and process use it): invalid depth is said once per run, every
    clock jump each time, as info events naming the frame."""
    from hpt4m_app.session import Session
    from hpt4m_app.settings import load_app_config

    ts = builders.ros2_typestore()
    pairs = []
    for i in range(4):
        _, d = make_frame_arrays(i)
        d[10, :] = np.nan
        pairs.append(builders.valid_image_pair(ts, i, depth_encoding="32FC1", depth=d))
    stamps = [10**9, 10**9 + 33_333_333, 11 * 10**9 + 33_333_333, 11 * 10**9 + 66_666_666]
    bag = builders.write_bag(tmp_path / "b2", pairs, stamps_ns=stamps)
    cfg = load_app_config(overrides={"server": {"tracker_process": False}})
    session = Session(cfg, str(bag), loop=False)
    try:
        assert len(list(session.play())) == 4
        texts = [e.text for e in session.events.newest_first()][::-1]
    finally:
        session.stop()
    depth = [t for t in texts if "depth pixels were NaN" in t]
    assert depth == [f"frame 0: {W} depth pixels were NaN, infinite or negative: treated as holes "
                     "(said once; every frame's report counts its own)"]
    assert [t for t in texts if "timestamp" in t] == [
        "frame 2: timestamp jumped 10.000 s ahead: the map heated and cooled 0.200 s only (thermal.max_dt)"]
