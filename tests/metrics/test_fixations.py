"""pymovements' I-VT on the head: a still - turn - still head gives two fixations at the known frames, with either
velocity; frames without a pose split a fixation; the Pupil-style AOI rows count the fixations on an instance."""

from __future__ import annotations

import numpy as np
import pytest

from hpt4m.metrics.fixations import FixationParams, detect_fixations, fixation_mask, pupil_aoi_metrics
from tests.metrics.test_scanpath import spinning_trial


def still_turn_still(tmp_path, yaw_gap=None):
    """3 s at 30 fps: still at yaw 0 for 1 s (frames 0-29), a 1 s turn to 40 deg (30-59), still (60-89); one
    instance straight ahead of the first look, one of the second."""
    trial = spinning_trial(tmp_path)
    t = trial.t
    trial.yaw_deg = np.clip((t - 1.0) * 40.0, 0.0, 40.0)
    if yaw_gap is not None:
        trial.yaw_deg[yaw_gap] = np.nan
        trial.pitch_deg[yaw_gap] = np.nan
    a = np.radians(40.0)
    trial.meta["instances"] = [dict(trial.meta["instances"][0]),
                               dict(trial.meta["instances"][0], id=1, number=2, x=2.0 * np.cos(a), y=2.0 * np.sin(a))]
    return trial


@pytest.mark.parametrize("velocity", ["window", "savitzky-golay"])
def test_two_fixations_at_the_known_frames(tmp_path, velocity):
    trial = still_turn_still(tmp_path)
    fix = detect_fixations(trial, FixationParams(velocity=velocity))
    assert len(fix) == 2
    (a0, b0), (a1, b1) = fix
    # the 0.5 s window (15 frames) reaches into the turn 7 frames early and leaves it 7 frames late
    assert a0 == 0 and 20 <= b0 < 30 and 60 <= a1 <= 70 and b1 == 89
    mask = fixation_mask(trial, fixations=fix)
    assert mask[:b0 + 1].all() and not mask[35:55].any()


def test_a_frame_without_pose_splits_a_fixation(tmp_path):
    trial = still_turn_still(tmp_path, yaw_gap=[80])
    fix = detect_fixations(trial)
    assert len(fix) >= 3 and all(not (a <= 80 <= b) for a, b in fix)  # the window's ends on it are unknown too
    assert fix[0] == detect_fixations(still_turn_still(tmp_path))[0]  # the first look is untouched


def test_pupil_rows_count_fixations_on_each_instance(tmp_path):
    trial = still_turn_still(tmp_path)
    fix = detect_fixations(trial)
    rows = {r["aoi label"]: r for r in pupil_aoi_metrics(trial, "rec-1", "synthetic:hand-made")}
    first, second = rows["red_ball #1"], rows["red_ball #2"]
    assert first["total fixations"] == 1 and second["total fixations"] == 1
    assert first["time to first fixation [ms]"] == 0.0
    assert second["time to first fixation [ms]"] == pytest.approx(1000 * trial.t[fix[1][0]], abs=1.0)  # ms of s to 3 places
    assert first["total fixation duration [ms]"] == pytest.approx(1000 * (fix[0][1] + 1) / 30.0, abs=0.5)
    assert first["average fixation duration [ms]"] == first["total fixation duration [ms]"]
    assert first["recording id"] == "rec-1" and first["label id"] == 0 and second["label id"] == 1


def test_unknown_velocity_is_refused(tmp_path):
    with pytest.raises(ValueError, match="expected 'window' or 'savitzky-golay'"):
        detect_fixations(still_turn_still(tmp_path), FixationParams(velocity="fast"))
