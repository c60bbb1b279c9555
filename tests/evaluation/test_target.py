"""3D target accuracy end to end on the simulator: the map's attended point against the truly fixated one."""

import numpy as np
import pytest

from hpt4m.evaluation.target import evaluate_target
from hpt4m.sim import Simulator, load_scene
from hpt4m_app.settings import load_app_config


def frames(scene: str, n: int, width: int = 160):
    sim = Simulator(load_scene(scene), width=width)
    return (sim.frame(i) for i in range(n))


def test_true_pose_on_two_balls_hits_the_ball_it_looks_at():
    # the camera stands behind the subject, who dwells on a ball for 4 s: the head and the camera see the same side
    res = evaluate_target(frames("two-balls", 110), load_app_config(None), poses=("truth",))
    r = res["pose"]["truth"]
    assert res["frames"] == 110 and r["fixation_frames"] > 60 and r["true_target_on_object_share"] == 1.0
    hit, roi = r["gaze_hit"], r["roi"]
    # the gaze's first mapped surface lies on the true gaze line (0 deg); the camera sees the ball (radius 3.35 cm)
    # from its side, so the mapped surface nearest the line is up to a radius deeper than the cap the head looks at
    assert hit["coverage"] > 0.9 and hit["median_m"] < 0.0335 + 0.01 and hit["median_deg"] < 0.01
    # the attended ROI's centre is the ball's hot cap, a few cm from the fixated point, once the map has one: the first
    # ~1.7 s heat the ball up to the slice (no ROI yet)
    assert roi["n"] >= 110 - 55 and roi["median_m"] < 0.08 and roi["within_share"] > 0.9 and roi["median_deg"] < 4
    assert res["anchor"]["distance_m"] == 0.307 and res["anchor"]["angle_deg"] == 19.8


def test_no_true_target_gives_empty_figures_and_a_note():
    def without_target():
        for f in frames("two-balls", 12):
            f.truth.gaze_point = None  # as a recording made before the field existed
            yield f

    res = evaluate_target(without_target(), load_app_config(None), poses=("truth",))
    assert "note" in res and res["frames_with_true_target"] == 0
    s = res["pose"]["truth"]["roi"]
    assert s["frames"] == 0 and s["median_m"] is None and s["within_share"] is None


@pytest.mark.slow
def test_tracked_helmet_pose_on_clustered_against_truth():
    res = evaluate_target(frames("clustered", 600, 320), load_app_config(None), poses=("truth", "tracked"))
    tr, tk = res["pose"]["truth"]["gaze_hit"], res["pose"]["tracked"]["gaze_hit"]
    assert tk["coverage"] > 0.9 and tk["median_m"] < 0.10 and tk["median_deg"] < 5.0
    assert abs(tk["median_m"] - tr["median_m"]) < 0.03  # tracking adds little to the map's own error
    assert np.isfinite(res["pose"]["tracked"]["roi"]["median_m"])
