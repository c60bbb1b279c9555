"""Attention metrics: visits and AOI figures on frames whose answer is known, and the truth check on a real run."""

from __future__ import annotations

import numpy as np
import pytest

from hpt4m.metrics.attention import aoi_figures, visits


def test_visits_bridge_short_gaps_and_add_one_period():
    t = np.arange(0, 10, 0.1)  # 10 Hz
    on = np.zeros(len(t), bool)
    on[10:20] = True  # 1.0-1.9 s
    on[23:30] = True  # 2.3-2.9 s: a 0.3 s hole, bridged
    on[50:52] = True  # 5.0-5.1 s: 0.2 s long, a separate visit
    v = visits(t, on, 0.1, gap=0.5)
    assert v == [pytest.approx((1.0, 3.0)), pytest.approx((5.0, 5.2))]
    assert visits(t, on, 0.1, gap=0.5, min_visit=0.5) == [pytest.approx((1.0, 3.0))]
    assert len(visits(t, on, 0.1, gap=0.1)) == 3
    f = aoi_figures(v, t0=0.5)
    assert f == {"first_attention_s": 0.5, "dwell_s": pytest.approx(2.2), "visits": 2, "mean_visit_s": pytest.approx(1.1),
                 "revisits": 1}
    assert aoi_figures([], 0.0)["first_attention_s"] is None


def test_progress_over_time_steps_and_samples():
    from types import SimpleNamespace

    from hpt4m.metrics.attention import progress_over_time

    t = np.arange(10.0, 13.0, 0.5)  # 6 frames from t0 = 10 s
    trial = SimpleNamespace(t=t, t0=10.0, discovered=np.array([np.nan, 0, 0, 1, 1, 2.0]),
                            instances=np.array([np.nan, 2, 3, 3, 3, 3.0]), coverage=np.array([0, 1, 2, 3, 4, 5.0]))
    out = progress_over_time(trial)
    assert out["discovered_over_time"] == [[0.5, 0, 2], [1.0, 0, 3], [1.5, 1, 3], [2.5, 2, 3]]
    assert out["coverage_over_time"] == [[0.0, 0.0], [1.0, 2.0], [2.0, 4.0]]


def test_head_speed_keeps_turns_and_averages_jitter_out():
    from types import SimpleNamespace

    from hpt4m.metrics.attention import head_speed

    fps = 30.0
    t = np.arange(90) / fps

    def trial(yaw_deg):
        y = np.radians(yaw_deg)
        g = np.stack([np.cos(y), np.sin(y), np.zeros_like(y)], 1)
        per_frame = np.r_[np.nan, np.abs(np.diff(yaw_deg)) * fps]
        return SimpleNamespace(t=t, period=1 / fps, gaze_dir=g, gaze_speed=per_frame)

    turn = trial(20.0 * t)  # a steady 20 deg/s turn
    assert head_speed(turn, 0.5)[8:-8] == pytest.approx(20.0, rel=1e-6)
    still = trial(np.where(np.arange(90) % 2, 0.25, -0.25))  # a still head whose tracked yaw jitters by 0.5 deg a frame
    assert np.nanmin(still.gaze_speed) == pytest.approx(15.0)  # per frame: as fast as a slow turn
    assert np.all(head_speed(still, 0.5)[8:-8] <= 1.0) and np.all(head_speed(still, 0.5) < 2.0)  # still (ends: shorter windows)
    assert head_speed(still, 0.0) is still.gaze_speed  # window 0: the trace's own speed
    gap = trial(20.0 * t)
    gap.gaze_dir[40] = np.nan  # a frame without a pose
    s = head_speed(gap, 0.5)
    assert np.isnan(s[[32, 48]]).all() and np.isfinite(s[[31, 49]]).all()  # frames whose window ends on it
