"""The engine: stages composed, parameters set at run time with validation, pose from truth, no-pose frames."""

import copy
import threading

import numpy as np
import pytest

from hpt4m import ConfigError, Engine, FrameResult
from hpt4m.config import Config
from hpt4m.errors import ModelError
from hpt4m.sources.base import FrameSource
from hpt4m.types import GroundTruth, TrackResult
from tests.thermal.thermal_scenes import head_looking_at, pixel_point, wall_frame

HEAD = np.array([-0.8, -0.2, 1.5])
T = head_looking_at(HEAD, pixel_point(320, 240, 2.5))  # the box face


def truth_frame(i):
    f = wall_frame(i / 30, i, box=(280, 200, 360, 280, 2.5))
    f.truth = GroundTruth(T_camera_head=T, T_world_camera=np.eye(4))
    return f


def truth_engine(**thermal) -> Engine:
    cfg = Config()
    cfg.thermal.pose = "truth"
    for k, v in thermal.items():
        setattr(cfg.thermal, k, v)
    return Engine(cfg)


def test_step_returns_a_frame_result_with_heat_rois_and_timings():
    eng = truth_engine()
    for i in range(60):
        r = eng.step(truth_frame(i))
    assert isinstance(r, FrameResult)
    assert r.pose is not None and np.allclose(r.pose.T_camera_head, T)
    assert len(r.voxel_heat) > 0 and r.voxel_heat.max() > 0.5
    assert len(r.points) == len(r.point_heat) == len(r.point_colors)
    assert r.rois and r.rois[0].total_heat >= r.rois[-1].total_heat
    u0, v0, u1, v1 = r.rois[0].box
    assert u0 <= 320 < u1 and v0 <= 240 < v1  # the ROI holds the stared-at pixel
    assert {"track", "thermal", "rois", "total"} <= set(r.timings_ms)


def test_set_param_validates_and_applies_live():
    eng = truth_engine()
    assert eng.set_param("thermal.heat_rate", 1) == 1.0
    assert eng.thermal.cfg.heat_rate == 1.0
    with pytest.raises(ConfigError, match="above the maximum"):
        eng.set_param("thermal.heat_rate", 99.0)
    with pytest.raises(ConfigError, match="not one of"):
        eng.set_param("thermal.occlusion", "x-ray")
    with pytest.raises(ConfigError, match="unknown key"):
        eng.set_param("thermal.heat_rat", 0.5)
    with pytest.raises(ConfigError, match="unknown section"):
        eng.set_param("thermo.heat_rate", 0.5)
    eng.step(truth_frame(0))
    eng.step(truth_frame(6))  # 0.2 s at heat rate 1
    assert eng.thermal.store.heat.max() > 0.15


def test_set_param_from_another_thread_while_stepping():
    eng = truth_engine()
    stop = threading.Event()

    sets = []

    def slider():
        v = 0.1
        while not stop.is_set():
            sets.append(eng.set_param("thermal.slice_percent", v * 100))
            v = 1.0 if v < 0.5 else 0.1
    th = threading.Thread(target=slider)
    th.start()
    try:
        results = [eng.step(truth_frame(i)) for i in range(15)]
    finally:
        stop.set()
        th.join()
    assert len(sets) > 15 and set(sets) == {10.0, 100.0}  # the slider really moved while the engine stepped
    assert eng.get_param("thermal.slice_percent") in (10.0, 100.0)
    assert all(isinstance(r, FrameResult) and r.pose is not None for r in results)
    assert results[-1].voxel_heat.max() > 0 and results[-1].rois  # the map kept heating and cutting ROIs


def test_reset_map_and_frames_without_truth_pose():
    eng = truth_engine()
    for i in range(10):
        eng.step(truth_frame(i))
    eng.reset_map()
    assert len(eng.thermal) == 0
    r = eng.step(wall_frame(1.0, 11))  # no truth: no pose, the map only cools
    assert r.pose is None and "no ground truth" in r.track.reason and r.voxel_heat.size == 0


def test_ooi_hook_sees_each_result():
    seen = []

    class Stage:
        def update(self, frame, result):
            seen.append((frame.index, len(result.rois)))
            return "ok"

    eng = truth_engine()
    eng.ooi = Stage()
    r = eng.step(truth_frame(0))
    assert r.ooi == "ok" and seen == [(0, 0)] and "ooi" in r.timings_ms


def test_default_engine_maps_with_the_trackers_pose():
    # The default path (thermal.pose: tracked) end to end on simulator frames: the map must be driven by the
    # tracker's pose, not the truth, and that pose must be close to the truth.
    from hpt4m.geometry import rotation_angle
    from hpt4m.sources import open_source

    cfg = Config()
    cfg.ooi.stage = False
    assert cfg.thermal.pose == "tracked"
    truth_cfg = copy.deepcopy(cfg)
    truth_cfg.thermal.pose = "truth"
    with Engine(cfg) as eng, Engine(truth_cfg) as ref, open_source("synthetic:yaw-sweep") as src:
        results, ref_results = [], []
        for _ in range(40):
            f = src.read()
            results.append(eng.step(f))
            ref_results.append(ref.step(f))
    tracked = [r for r in results if r.pose is not None]
    assert len(tracked) >= 36
    for r in tracked:
        assert r.track.pose is not None and r.pose is r.track.pose  # what the map used is what the tracker said
        truth = r.frame.truth.T_camera_head
        assert not np.array_equal(r.pose.T_camera_head, truth)  # a real estimate, not the truth passed through
        assert np.degrees(rotation_angle(r.pose.T_camera_head[:3, :3], truth[:3, :3])) < 3.0
        assert np.linalg.norm(r.pose.T_camera_head[:3, 3] - truth[:3, 3]) < 0.03
    # and the tracked gaze heated the map where the true gaze does: heat-weighted centroids within 5 cm
    got, want = results[-1], ref_results[-1]
    assert len(got.voxel_heat) > 50 and got.voxel_heat.max() > 0.5 * want.voxel_heat.max()

    def centroid(r):
        return (r.voxel_centres * r.voxel_heat[:, None]).sum(0) / r.voxel_heat.sum()
    assert np.linalg.norm(centroid(got) - centroid(want)) < 0.05


class _FrameList(FrameSource):
    """Frames held in a list, played as a finite, seekable file: the read-ahead worker runs over them."""

    kind, seekable = "list", True

    def __init__(self, frames):
        super().__init__()
        self.frames, self.frame_count, self.intrinsics, self._next = frames, len(frames), frames[0].intrinsics, 0

    def _read(self):
        self._next += 1
        return self.frames[self._next - 1] if self._next <= len(self.frames) else None

    def _seek(self, index):
        self._next = index


def test_tracking_ahead_on_the_read_ahead_worker_gives_the_poses_of_tracking_inline():
    # serve and process track the head on the read-ahead worker (FrameSource.prepare = Engine.track_ahead) while
    # the engine maps the frame before: the tracker must see the same frames in the same order, so the poses and
    # the map are exactly those of a plain step-by-step run, across a seek back to the start and a reset
    from hpt4m.sources import open_source

    cfg = Config()
    cfg.ooi.stage = False
    with open_source("synthetic:yaw-sweep") as sim:
        frames = [sim.read() for _ in range(24)]
    with Engine(cfg) as inline:
        want = [inline.step(f) for f in frames]
    with Engine(cfg) as eng:
        src = _FrameList(frames)
        src.read_ahead = 4
        workers = set()
        src.prepare = lambda f: (workers.add(threading.current_thread().name), eng.track_ahead(f))
        got = [eng.step(src.read()) for _ in range(10)]
        src.seek(0)  # as the workbench loops: the seek stops the worker, then the engine forgets the old time
        eng.reset()
        assert eng.tracked_ahead_count == 0
        got = [eng.step(f) for f in iter(src.read, None)]
    assert workers == {"hpt4m-read-ahead"}
    assert len(got) == len(want) == 24 and sum(r.pose is not None for r in got) >= 20
    for a, b in zip(got, want):
        assert (a.pose is None) == (b.pose is None)
        if a.pose is not None:
            np.testing.assert_array_equal(a.pose.T_camera_head, b.pose.T_camera_head)
        assert a.timings_ms["track"] > 0  # the tracker's time, spent on the worker, is still reported
    np.testing.assert_array_equal(got[-1].voxel_heat, want[-1].voxel_heat)


def test_a_tracker_error_raised_ahead_is_raised_by_the_step_of_its_frame():
    class Failing:
        def __init__(self):
            self.seen = []

        def update(self, frame):
            self.seen.append(frame.index)
            if frame.index == 3:
                raise ModelError("the tracker's model broke on frame 3")
            return TrackResult(pose=None, reason="nothing to see")

        def reset(self):
            pass

    tracker = Failing()
    frames = [truth_frame(i) for i in range(6)]
    with Engine(Config(), tracker=tracker) as eng:
        eng.ooi = None
        src = _FrameList(frames)
        src.read_ahead, src.prepare = 4, eng.track_ahead
        for i in range(3):
            assert eng.step(src.read()).track.reason == "nothing to see"
        with pytest.raises(ModelError, match="frame 3"):
            eng.step(src.read())  # raised here, on the engine's thread, not lost on the worker
        assert eng.step(src.read()).frame.index == 4
    assert tracker.seen[:6] == [0, 1, 2, 3, 4, 5]  # each frame tracked once, in order


def test_parameter_changes_report_what_they_rebuilt():
    """One policy in the engine: ooi.* rebuilds the OOI stage (closing the old one), the classifier is swapped
    in place, tracker.* and thermal.pose ask the caller to re-track what it read ahead."""
    with Engine(Config()) as eng:
        stage = eng.ooi
        fx = eng.apply_params({"ooi.search_every": 4})
        assert fx.ooi_rebuilt and not fx.retrack and eng.ooi is not stage
        assert fx.notes == ["OOI stage rebuilt (ooi.search_every = 4): type and instances start afresh"]
        assert stage.searcher.closed  # the old stage's worker is stopped
        stage = eng.ooi
        fx = eng.apply_params({"ooi.classifier": eng.get_param("ooi.classifier")})
        assert not fx.ooi_rebuilt and fx.notes == [] and eng.ooi is stage
        assert eng.apply_params({"thermal.pose": "truth"}).retrack
        assert not eng.apply_params({"thermal.heat_rate": 0.5}).retrack
        eng.set_param("tracker.filter.enabled", False)
        assert eng.last_param_effects.retrack and not eng.last_param_effects.ooi_rebuilt
