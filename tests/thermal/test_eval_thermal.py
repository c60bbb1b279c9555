"""The thermal metrics: slice centroid, object heat, and `eval thermal` end to end on a short two-balls run."""

import json

import cv2
import numpy as np

from hpt4m_app.cli import main
from hpt4m.evaluation.thermal import object_heat, top_slice_centroid


def test_top_slice_centroid_weights_the_hot_core():
    centres = np.array([[0.0, 0, 0], [1.0, 0, 0], [2.0, 0, 0]])
    heat = np.array([1.0, 0.8, 0.1])
    c = top_slice_centroid(centres, heat, 25.0)  # 0.1 < 0.75 * max: the third voxel is outside the slice
    assert np.allclose(c, [0.8 / 1.8, 0, 0])
    assert np.allclose(top_slice_centroid(centres, heat, 100.0), [(0.8 + 0.2) / 1.9, 0, 0])
    assert top_slice_centroid(centres, np.zeros(3), 25.0) is None
    assert top_slice_centroid(np.zeros((0, 3)), np.zeros(0), 25.0) is None


def test_object_heat_is_the_hottest_voxel_within_reach():
    centres = np.array([[0.0, 0, 0], [0.05, 0, 0], [0.5, 0, 0]])
    heat = np.array([0.3, 0.6, 0.9])
    assert object_heat(centres, heat, np.zeros(3), 0.1) == 0.6
    assert object_heat(centres, heat, np.array([2.0, 0, 0]), 0.1) == 0.0


def test_eval_thermal_on_two_balls(tmp_path, capsys):
    # 10 s at 15 fps: a dwell on the left ball, the switch to the right one, and part of its dwell
    out = tmp_path / "t.json"
    rc = main(["eval", "thermal", "synthetic:two-balls", "--frames", "300", "--stride", "2", "--json", str(out),
               "--occlusion", "visibility", "--occlusion", "none", "--no-noise", "--plot", str(tmp_path / "p.png"),
               "--target", "0.03"])
    assert rc == 0
    res = json.loads(out.read_text())
    assert res["frames"] == 150 and res["pose_rate"] > 0.9
    assert res["sensor_overrides"]["depth_noise"] == {"enabled": False}
    vis, none = res["occlusion"]["visibility"], res["occlusion"]["none"]
    # heat lands on the ball (5 cm radius), never nearer its centre than the visible surface allows
    le, floor = vis["landing_error_m"], vis["landing_floor_visible_m"]
    assert le["n"] > 10 and floor["n"] > 0
    assert 0.02 < floor["mean"] < 0.05
    assert floor["mean"] - 0.005 < le["mean"] < 0.08
    off = vis["landing_offset_visible_m"]
    assert off["n"] == floor["n"] and 0 < off["mean"] < le["mean"]  # nearer the seen surface than the centre
    assert vis["switch_time_s"]["n"] == 1 and 1.0 < vis["switch_time_s"]["mean"] < 3.0
    # the visibility test heats (almost) nothing the head cannot see; x-ray casting heats the bench and wall behind
    # the ball so much that the hottest slice leaves the ball
    assert vis["xray_heat_fraction"] < 0.01 and none["xray_heat_fraction"] > 0.3
    assert none["landing_error_m"]["mean"] > 0.1
    printed = capsys.readouterr().out
    assert "visibility" in printed and "subject mask" in printed
    # the subject mask (the default silhouette) against the simulator's pixel truth: all of him, nothing else
    assert vis["subject_missed_fraction"] < 0.01 and vis["object_masked_fraction"] == 0.0
    assert vis["other_masked_fraction"] < 0.001 and vis["subject_heat_fraction"] < 0.001
    assert len(vis["landing_series"]["t"]) == le["n"] and len(vis["landing_series"]["floor_t"]) == floor["n"]
    img = cv2.imread(str(tmp_path / "p.png"))  # BGR; the visibility points are matplotlib's tab:red (214, 39, 40)
    red = (np.abs(img.astype(int) - (40, 39, 214)).sum(axis=2) < 30).sum()
    assert img.shape[1] > 600 and red > 50


def test_sensor_flags_need_a_synthetic_source(tmp_path, capsys):
    rc = main(["eval", "thermal", str(tmp_path), "--json", str(tmp_path / "t.json"), "--no-noise"])
    assert rc == 2 and "not a synthetic scene" in capsys.readouterr().err
    assert not (tmp_path / "t.json").exists()
