"""TrackerProcess: a built-in tracker in a child process (what serve and process run) answers exactly as the
tracker does in-process, takes new settings without a restart, and a child that dies costs one frame, with a clear
error, not the run."""

from __future__ import annotations

import copy
import os
import signal
import time

import numpy as np
import pytest

from hpt4m import Engine
from hpt4m.config import Config
from hpt4m.errors import HPT4MError
from hpt4m.tracking import make_tracker
from hpt4m.tracking.process import TrackerProcess
from tests.helpers import synthetic_frames


@pytest.fixture(scope="module")
def yaw_sweep_start():
    """The first 16 frames of the yaw sweep (not conftest's sweep_frames, which start at frame 60)."""
    return synthetic_frames("yaw-sweep", n=16)


def test_the_child_gives_the_poses_and_details_of_the_tracker_in_process(yaw_sweep_start):
    cfg = Config().tracker
    here, child = make_tracker(cfg), TrackerProcess(copy.deepcopy(cfg))
    try:
        for f in yaw_sweep_start:
            a, b = here.update(f), child.update(f)
            assert (a.pose is None) == (b.pose is None) and a.reason == b.reason
            if a.pose is not None:
                np.testing.assert_array_equal(a.pose.T_camera_head, b.pose.T_camera_head)
                assert a.pose.timestamp == b.pose.timestamp == f.timestamp
            assert type(a.detail) is type(b.detail) and a.detail.labels == b.detail.labels
            np.testing.assert_array_equal(a.detail.balls_px, b.detail.balls_px)
        here.reset()
        child.reset()
        a, b = here.update(yaw_sweep_start[0]), child.update(yaw_sweep_start[0])  # both start again from no history
        np.testing.assert_array_equal(a.pose.T_camera_head, b.pose.T_camera_head)
    finally:
        child.close()


def test_new_settings_reach_the_child_without_a_restart(yaw_sweep_start):
    with Engine(Config(), tracker_process=True) as eng:
        eng.ooi = None
        assert eng.step(yaw_sweep_start[0]).pose is not None
        pid = eng.tracker.pid
        eng.set_param("tracker.kind", "aruco")  # the helmet scene has no marker
        r = eng.step(yaw_sweep_start[1])
        assert r.pose is None and r.track.reason == "no ArUco marker in view"
        assert isinstance(eng.tracker, TrackerProcess) and eng.tracker.pid == pid
        tracker = eng.tracker
        assert tracker.alive
    assert not tracker.alive and tracker.pid is None  # Engine.close ends the child
    with pytest.raises(ProcessLookupError):  # and waits for it: nothing is left of it
        os.kill(pid, 0)


def test_a_dead_child_costs_one_frame_with_a_clear_error_then_tracking_goes_on(yaw_sweep_start):
    child = TrackerProcess(Config().tracker)
    try:
        assert child.update(yaw_sweep_start[0]).pose is not None
        os.kill(child.pid, signal.SIGKILL)
        deadline = time.monotonic() + 10.0
        while child.alive and time.monotonic() < deadline:  # alive reaps the killed child
            time.sleep(0.01)
        assert not child.alive
        with pytest.raises(HPT4MError, match=r"tracker process \(helmet\) failed on frame 1.*starts it again"):
            child.update(yaw_sweep_start[1])
        assert child.update(yaw_sweep_start[2]).pose is not None  # a fresh child, from no history
    finally:
        child.close()


def test_a_plugin_tracker_stays_in_the_engines_process():
    from hpt4m.tracking import register_tracker, unregister_tracker
    from hpt4m.types import TrackResult

    class Still:
        def update(self, frame):
            return TrackResult(pose=None, reason="still")

        def reset(self):
            pass

    register_tracker("still-test", lambda cfg: Still())
    try:
        cfg = Config()
        cfg.tracker.kind = "still-test"
        with Engine(cfg, tracker_process=True) as eng:
            assert isinstance(eng.tracker, Still)  # a fresh interpreter could not import its factory
    finally:
        unregister_tracker("still-test")
