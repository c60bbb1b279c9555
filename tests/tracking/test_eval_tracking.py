"""Tracking metrics on records with known errors, and the `hpt4m eval tracking` verb end to end."""

from __future__ import annotations

import json

import numpy as np

from hpt4m_app.cli import main
from hpt4m.evaluation.tracking import TrackingRecord, frame_errors, summarize, world_yaw
from hpt4m.geometry import euler_to_R, make_T
from tests.helpers import R_CAM_WORLD

T_WORLD_CAMERA = make_T(R_CAM_WORLD.T, [0.6, 2.5, 1.35])


def _T(yaw_deg):
    return make_T(R_CAM_WORLD @ euler_to_R(np.radians(yaw_deg)), [0, 0, 2.0])


def test_world_yaw_of_known_heading():
    assert np.isclose(np.degrees(world_yaw(T_WORLD_CAMERA, _T(30.0))), 30.0)
    assert np.isclose(abs(np.degrees(world_yaw(T_WORLD_CAMERA, _T(180.0)))), 180.0)


def test_metrics_of_known_errors():
    recs = [
        TrackingRecord(0.0, T_WORLD_CAMERA, _T(10.0), _T(11.0), 2.0),  # 1° off
        TrackingRecord(0.1, T_WORLD_CAMERA, _T(179.0), _T(-178.0), 4.0),  # 3° off across ±180
        TrackingRecord(0.2, T_WORLD_CAMERA, _T(0.0), _T(180.0), 3.0),  # a front/back flip
        TrackingRecord(0.3, T_WORLD_CAMERA, _T(0.0), None, 1.0, reason="one ball"),
    ]
    m = summarize(frame_errors(recs))
    assert m["frames"] == 4 and m["tracked_fraction"] == 0.75
    assert np.isclose(m["yaw_error_deg"]["mean"], (1 + 3 + 180) / 3, atol=1e-3)
    assert m["front_back_flips"] == 1
    assert m["position_error_mm"]["mean"] == 0.0
    assert m["ms_per_frame"]["median"] == 2.5
    assert m["untracked_reasons"] == {"one ball": 1}
    assert np.isclose(m["tracked_within_5deg_fraction"], 0.5)


def test_eval_tracking_verb_writes_json_and_plot(tmp_path):
    out, png = tmp_path / "m.json", tmp_path / "yaw.png"
    rc = main(["eval", "tracking", "synthetic:yaw-sweep", "--frames", "12", "--json", str(out), "--plot", str(png), "--iris"])
    assert rc == 0
    m = json.loads(out.read_text())
    for k in ("frames", "tracked_fraction", "yaw_error_deg", "angular_error_deg", "position_error_mm", "front_back_flips", "ms_per_frame"):
        assert k in m
    assert m["frames"] == 12 and m["tracked_fraction"] == 1.0 and m["yaw_error_deg"]["mean"] < 1.0
    assert png.stat().st_size > 10_000
