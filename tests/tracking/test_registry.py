"""The tracker seam: the registry by name, the config's per-tracker sections and their old flat keys, a toy
tracker registered from this test (no file in hpt4m/ or app/ knows it) running through the Engine, and the
typed details the status panel and the overlay read."""

from __future__ import annotations

import copy
from dataclasses import dataclass, field

import numpy as np
import pytest

from hpt4m import Engine
from hpt4m.config import check_field, default_yaml_text, load_config, param, save_config, to_dict
from hpt4m.errors import ConfigError
from hpt4m.geometry import rot_z, rotation_angle
from hpt4m.tracking import Tracker, make_tracker, register_tracker, tracker_names, unregister_tracker
from hpt4m.tracking.aruco import ArucoDetail
from hpt4m.tracking.helmet import HelmetDetail
from hpt4m.types import Frame, HeadPose, TrackResult

from .conftest import ball_pixels
from .test_aruco import R_CAM_WORLD, render_marker_frame


# ---------------------------------------------------------------- a toy tracker, known only to this test


@dataclass
class ToyConfig:
    """The toy tracker: the true pose turned about the head's up axis (kind: toy)."""

    yaw_offset_deg: float = param(30.0, "Turn of the reported pose from the truth about head z.", min=-180.0, max=180.0, unit="deg")


@dataclass
class ToyDetail:
    offset_deg: float
    marks: list = field(default_factory=list)

    def status_lines(self) -> list[str]:
        return [f"toy: offset {self.offset_deg:.0f}°"]

    def draw(self, image_rgb):
        image_rgb[:4, :4] = (255, 0, 255)  # a corner mark
        return image_rgb


class ToyTracker:
    def __init__(self, tracker_cfg) -> None:
        self.cfg = tracker_cfg.section("toy")
        self.frames_seen = 0

    def update(self, frame: Frame) -> TrackResult:
        self.frames_seen += 1
        if frame.truth is None:
            return TrackResult(pose=None, reason="the toy needs ground truth")
        T = frame.truth.T_camera_head.copy()
        T[:3, :3] = T[:3, :3] @ rot_z(np.radians(self.cfg.yaw_offset_deg))
        return TrackResult(pose=HeadPose(T, confidence=0.5, support=1, timestamp=frame.timestamp),
                           detail=ToyDetail(self.cfg.yaw_offset_deg), timings_ms={"toy": 0.0})

    def reset(self) -> None:
        self.frames_seen = 0


@pytest.fixture
def toy():
    register_tracker("toy", ToyTracker, ToyConfig)
    yield
    unregister_tracker("toy")


# ---------------------------------------------------------------- the registry


def test_builtins_are_registered_and_build_from_their_names(tracker_cfg):
    assert tracker_names()[:2] == ("helmet", "aruco")
    for name in ("helmet", "aruco"):
        cfg = copy.deepcopy(tracker_cfg)
        cfg.kind = name
        assert isinstance(make_tracker(cfg), Tracker)


def test_unknown_tracker_name_lists_the_registered_ones(tracker_cfg, toy):
    cfg = copy.deepcopy(tracker_cfg)
    cfg.kind = "magic"
    names = ", ".join(tracker_names())  # the built-ins (helmet, aruco, face) and the test's toy
    assert names.startswith("helmet, aruco") and names.endswith("toy")
    with pytest.raises(ConfigError, match=rf"'magic' is not a registered tracker; registered: {names}$"):
        make_tracker(cfg)
    with pytest.raises(ConfigError, match=rf"tracker.kind: 'magic' is not one of {names}$"):
        load_config(overrides={"tracker": {"kind": "magic"}})


def test_a_reserved_or_odd_name_is_refused():
    for bad in ("filter", "limits", "kind", "", "a b"):
        with pytest.raises(ConfigError):
            register_tracker(bad, ToyTracker)


def test_registering_a_name_again_is_a_no_op_for_the_same_tracker_and_an_error_for_another(toy):
    from hpt4m.tracking.helmet import HelmetTracker
    from hpt4m.tracking.helmet_config import HelmetTrackerConfig

    register_tracker("toy", ToyTracker, ToyConfig)  # the same factory and section: a no-op
    assert tracker_names().count("toy") == 1
    with pytest.raises(ConfigError, match="tracker 'toy' is already registered .*pass replace=True"):
        register_tracker("toy", HelmetTracker, ToyConfig)
    with pytest.raises(ConfigError, match="tracker 'toy' is already registered"):
        register_tracker("toy", ToyTracker, HelmetTrackerConfig)  # another section is another registration
    register_tracker("helmet", HelmetTracker, HelmetTrackerConfig)  # a built-in's own classes: its references
    with pytest.raises(ConfigError, match="tracker 'helmet' is already registered"):
        register_tracker("helmet", ToyTracker, ToyConfig)
    register_tracker("toy", ToyTracker, HelmetTrackerConfig, replace=True)
    assert load_config().tracker.section("toy") == HelmetTrackerConfig()


# ---------------------------------------------------------------- config sections


def test_sections_hold_each_trackers_settings(tmp_path):
    p = tmp_path / "user.yaml"
    p.write_text("tracker:\n  helmet:\n    iris: false\n  filter:\n    beta: 2.5\n  aruco:\n    dictionary: DICT_5X5_50\n")
    # an override touching the same sections keeps what the file set there
    cfg = load_config(p, overrides={"tracker": {"helmet": {"roi_pad": 0.2}, "limits": {"lost_after": 1.0}}}).tracker
    assert cfg.helmet.iris is False and cfg.helmet.roi_pad == 0.2
    assert cfg.filter.beta == 2.5 and cfg.filter.min_cutoff == 2.0
    assert cfg.limits.lost_after == 1.0 and cfg.aruco.dictionary == "DICT_5X5_50"
    assert cfg.section("helmet") is cfg.helmet and cfg.section("filter") is cfg.filter
    with pytest.raises(ConfigError, match="tracker.nope: no such section; tracker sections are: filter, limits, helmet, aruco"):
        cfg.section("nope")


@pytest.mark.parametrize("old, value, new", [
    ("iris", False, "tracker.helmet.iris"),
    ("ball_radius", 0.03, "tracker.helmet.ball_radius"),
    ("aruco_dictionary", "DICT_5X5_50", "tracker.aruco.dictionary"),
    ("aruco_markers", [], "tracker.aruco.markers"),
    ("filter_beta", 3.0, "tracker.filter.beta"),
    ("filter", False, "tracker.filter.enabled"),
    ("lost_after", 1.0, "tracker.limits.lost_after"),
])
def test_old_flat_keys_name_their_new_place(tmp_path, old, value, new):
    p = tmp_path / "old.yaml"
    p.write_text(f"tracker:\n  {old}: {value!r}\n".replace("'", ""))
    with pytest.raises(ConfigError, match=rf"{p}: tracker.{old}: this key moved to {new}"):
        load_config(p)
    with pytest.raises(ConfigError, match=rf"tracker.{old}: this key moved to {new}"):
        load_config(overrides={"tracker": {old: value}})
    cfg = load_config()
    cfg.ooi.stage = False
    with Engine(cfg) as eng, pytest.raises(ConfigError, match=rf"tracker.{old}: this key moved to {new}"):
        eng.set_param(f"tracker.{old}", value)


def test_set_param_takes_three_level_paths_and_rebuilds_the_tracker():
    cfg = load_config()
    cfg.ooi.stage = False
    with Engine(cfg) as eng:
        first = eng.tracker
        assert first.iris.enabled
        assert eng.set_param("tracker.helmet.iris", False) is False
        assert eng.get_param("tracker.helmet.iris") is False
        assert eng.tracker is not first and not eng.tracker.iris.enabled
        eng.set_param("tracker.filter.enabled", False)
        assert eng.tracker.use_filter is False
        eng.set_param("tracker.kind", "aruco")
        assert type(eng.tracker).__name__ == "ArucoTracker"
        with pytest.raises(ConfigError, match="above the maximum"):
            eng.set_param("tracker.helmet.iris_rate", 2.0)
        with pytest.raises(ConfigError, match="unknown section 'nope'; tracker has sections: filter, limits"):
            eng.set_param("tracker.nope.x", 1)
        eng.set_param("thermal.heat_rate", 0.5)  # two levels still work
        assert eng.get_param("thermal.heat_rate") == 0.5


# ---------------------------------------------------------------- a registered tracker through the Engine


def test_toy_tracker_has_a_validated_section_with_defaults(toy):
    cfg = load_config(overrides={"tracker": {"kind": "toy", "toy": {"yaw_offset_deg": -45}}}).tracker
    assert cfg.section("toy").yaw_offset_deg == -45.0 and cfg.toy.yaw_offset_deg == -45.0
    assert load_config().tracker.section("toy").yaw_offset_deg == 30.0  # not named: its defaults
    with pytest.raises(ConfigError, match=r"tracker.toy.yaw_offset_deg: 400.0 deg is above the maximum 180.0"):
        load_config(overrides={"tracker": {"toy": {"yaw_offset_deg": 400}}})
    with pytest.raises(ConfigError, match=r"tracker.toy.speed: unknown key; allowed keys are: yaw_offset_deg"):
        load_config(overrides={"tracker": {"toy": {"speed": 1}}})
    assert to_dict(cfg)["toy"] == {"yaw_offset_deg": -45.0}  # a saved config holds every registered section...
    assert "toy:" not in default_yaml_text()  # ...configs/default.yaml the built-ins' only
    assert check_field(type(cfg), "kind", "toy") == "toy"


def test_a_saved_config_keeps_the_registered_section(toy, tmp_path):
    cfg = load_config(overrides={"tracker": {"kind": "toy", "toy": {"yaw_offset_deg": 12.5}}})
    save_config(cfg, tmp_path / "saved.yaml")
    back = load_config(tmp_path / "saved.yaml")
    assert back.tracker.kind == "toy" and back.tracker.section("toy").yaw_offset_deg == 12.5


def test_toy_tracker_drives_the_engine_with_pose_tracked(toy, sweep_frames):
    cfg = load_config(overrides={"tracker": {"kind": "toy", "toy": {"yaw_offset_deg": -40.0}}})
    cfg.ooi.stage = False
    assert cfg.thermal.pose == "tracked"  # the engine's default path
    with Engine(cfg) as eng:
        assert isinstance(eng.tracker, ToyTracker)
        for f in sweep_frames[:10]:
            r = eng.step(f)
        assert eng.tracker.frames_seen == 10
        T_true = sweep_frames[9].truth.T_camera_head
        # the map used the toy's pose, 40° off the truth, not the truth
        assert np.degrees(rotation_angle(r.pose.T_camera_head[:3, :3], T_true[:3, :3])) == pytest.approx(40.0, abs=1e-6)
        assert r.pose is r.track.pose and isinstance(r.track.detail, ToyDetail)
        assert r.track.status_lines() == ["tracked · support **1** · confidence **0.50**", "toy: offset -40°"]
        assert len(r.voxel_heat) and r.voxel_heat.max() > 0.0  # heat where the toy says the head looks...
        truth_cfg = copy.deepcopy(cfg)
        truth_cfg.thermal.pose = "truth"
        with Engine(truth_cfg) as truth_eng:
            for f in sweep_frames[:10]:
                rt = truth_eng.step(f)
        assert len(rt.voxel_heat) == 0  # ...where the true gaze in these frames finds no surface in range
        # a live change of the toy's section rebuilds it from the new value
        eng.set_param("tracker.toy.yaw_offset_deg", -10.0)
        r = eng.step(sweep_frames[10])
        T_true = sweep_frames[10].truth.T_camera_head
        assert eng.tracker.frames_seen == 1
        assert np.degrees(rotation_angle(r.pose.T_camera_head[:3, :3], T_true[:3, :3])) == pytest.approx(10.0, abs=1e-6)


# ---------------------------------------------------------------- the typed details


def test_helmet_detail_describes_and_draws_the_balls(sweep_frames, tracker_cfg):
    f = sweep_frames[0]
    r = make_tracker(tracker_cfg).update(f)
    assert r.pose is not None and isinstance(r.detail, HelmetDetail)
    assert r.confidence == r.pose.confidence and r.pose.support >= 3
    (line,) = r.detail.status_lines()
    named = sorted(lab for lab in r.detail.labels if lab)
    assert line.startswith(f"helmet: {len(r.detail.balls_px)} balls found, {len(named)} matched ({', '.join(named)})")
    assert "face" in line and (line.endswith(f"{len(r.detail.balls_px) - len(named)} not")
                               or len(named) == len(r.detail.balls_px))
    img = r.draw(f.color.copy())
    assert img.shape == f.color.shape and img.dtype == np.uint8
    # the green circle of each labelled ball lies on its true image position
    uv, rad = ball_pixels(f, tracker_cfg)
    names = [b.name for b in tracker_cfg.helmet.balls]
    changed = np.any(img != f.color, axis=2)
    for (u, v, _), lab in zip(r.detail.balls_px, r.detail.labels):
        if lab:
            k = names.index(lab)
            assert np.hypot(u - uv[k, 0], v - uv[k, 1]) < rad[k]
    u0, v0, u1, v1 = r.detail.helmet_box
    assert changed[v0, u0:u1].mean() > 0.9  # the ROI's top edge is drawn
    assert changed[:v0 - 2].sum() == 0  # nothing above it (no pose axes: those are debug.draw_overlay's)


def test_helmet_detail_on_a_failure_still_shows_what_was_found(sweep_frames, tracker_cfg):
    f = sweep_frames[0]
    black = Frame(color=np.zeros_like(f.color), depth=f.depth, intrinsics=f.intrinsics, timestamp=0.0, index=0)
    r = make_tracker(tracker_cfg).update(black)
    assert r.pose is None and r.confidence == 0.0
    assert r.status_lines() == [f"no pose: {r.reason}", "helmet: 0 balls found · no helmet ROI"]
    assert np.array_equal(r.draw(black.color.copy()), black.color)


def test_aruco_detail_outlines_the_marker(tracker_cfg):
    from hpt4m.geometry import euler_to_R, make_T
    from hpt4m.types import Intrinsics

    cfg = copy.deepcopy(tracker_cfg)
    cfg.kind = "aruco"
    intr = Intrinsics.from_fov(640, 480, 58.0)
    T = make_T(R_CAM_WORLD @ euler_to_R(np.radians(170.0), np.radians(5.0)), [0.05, -0.05, 1.2])
    f = render_marker_frame(T, cfg, intr)
    r = make_tracker(cfg).update(f)
    assert r.pose is not None and isinstance(r.detail, ArucoDetail)
    assert r.detail.ids == [0] and r.detail.corners_px.shape == (1, 4, 2)
    assert r.detail.status_lines()[0].startswith("ArUco: marker 0 · reprojection ")
    img = r.draw(f.color.copy())
    changed = np.any(img != f.color, axis=2)
    for u, v in np.round(r.detail.corners_px[0]).astype(int):
        assert changed[v - 2:v + 3, u - 2:u + 3].any()  # the outline passes through each corner
