"""Scanpaths: ordered visits, transition matrices and Krejtz entropies worked out by hand, MultiMatch of identical
paths, and a trial whose head never holds still (no fixation: empty figures, not zeros)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hpt4m.metrics.scanpath import (gaze_entropies, multimatch, ordered_visits, path_summary, revisits,
                                    transition_counts, transition_probabilities)


def test_two_object_scanpath():
    # A at 0-1 s and 3-4 s, B at 1.5-2.5 s: A -> B -> A
    order = ordered_visits({"B": [(1.5, 2.5)], "A": [(0.0, 1.0), (3.0, 4.0)]})
    assert order == [("A", 0.0, 1.0), ("B", 1.5, 2.5), ("A", 3.0, 4.0)]
    seq = [a for a, _, _ in order]
    labels, counts = transition_counts(seq)
    assert labels == ["A", "B"] and counts.tolist() == [[0, 1], [1, 0]]
    assert transition_probabilities(counts).tolist() == [[0.0, 1.0], [1.0, 0.0]]
    h = gaze_entropies(seq)
    # pi = (2/3, 1/3): H_s = 2/3 log2(3/2) + 1/3 log2(3) = 0.918296 bits; every row certain: H_t = 0
    assert h["stationary_entropy_bits"] == pytest.approx(2 / 3 * math.log2(1.5) + 1 / 3 * math.log2(3), abs=1e-6)
    assert h["stationary_entropy_bits"] == pytest.approx(0.918296, abs=1e-6)
    assert h["transition_entropy_bits"] == 0.0 and h["transition_entropy_norm"] == 0.0
    assert revisits(seq) == {"A": 1, "B": 0}


def test_known_transition_matrix_and_its_entropies():
    seq = ["A", "B", "C", "A", "C", "B", "A"]  # every off-diagonal transition once
    labels, counts = transition_counts(seq)
    assert labels == ["A", "B", "C"]
    assert counts.tolist() == [[0, 1, 1], [1, 0, 1], [1, 1, 0]]
    p = transition_probabilities(counts)
    assert np.allclose(p, [[0, 0.5, 0.5], [0.5, 0, 0.5], [0.5, 0.5, 0]])
    h = gaze_entropies(seq)
    # pi = (3/7, 2/7, 2/7): H_s = 3/7 log2(7/3) + 4/7 log2(7/2) = 1.556657; each row 1 bit: H_t = 1
    assert h["stationary_entropy_bits"] == pytest.approx(1.556657, abs=1e-6)
    assert h["transition_entropy_bits"] == pytest.approx(1.0, abs=1e-9)
    assert h["stationary_entropy_norm"] == pytest.approx(1.556657 / math.log2(3), abs=1e-6)
    assert h["transition_entropy_norm"] == pytest.approx(1 / math.log2(3), abs=1e-6)  # rounded to 6 places


def test_last_aoi_row_has_no_probabilities_and_self_transitions_count():
    labels, counts = transition_counts(["A", "A", "B"])
    assert counts.tolist() == [[1, 1], [0, 0]]
    p = transition_probabilities(counts)
    assert p[0].tolist() == [0.5, 0.5] and np.isnan(p[1]).all()  # B was never left
    s = path_summary([{"aoi": a, "duration_s": 1.0} for a in ("A", "A", "B")])
    assert s["transition_probabilities"] == [[0.5, 0.5], [None, None]]
    # pi = (2/3, 1/3); row A: 1 bit, row B: none -> H_t = 2/3
    assert s["transition_entropy_bits"] == pytest.approx(2 / 3, abs=1e-6) and s["total_revisits"] == 1


def test_empty_scanpath_is_empty_not_zero():
    s = path_summary([])
    assert s["sequence"] == [] and s["transition_counts"] == []
    assert s["total_revisits"] is None and s["mean_visit_s"] is None
    assert all(s[k] is None for k in ("stationary_entropy_bits", "transition_entropy_bits",
                                      "stationary_entropy_norm", "transition_entropy_norm"))


def _path(points):
    return [{"aoi": f"o{k}", "yaw_deg": y, "pitch_deg": p, "duration_s": d} for k, (y, p, d) in enumerate(points)]


def test_multimatch_of_identical_scanpaths_is_one():
    a = _path([(10.0, 20.0, 1.5), (-15.0, 25.0, 3.0), (30.0, 10.0, 0.8), (5.0, 30.0, 2.0)])
    sim = multimatch(a, a)
    assert set(sim) == {"vector", "direction", "length", "position", "duration"}
    assert all(v == pytest.approx(1.0, abs=1e-9) for v in sim.values())
    b = _path([(10.0, 20.0, 0.5), (-15.0, 25.0, 0.5), (30.0, 10.0, 3.0), (5.0, 30.0, 0.5)])  # same places, other times
    sim_b = multimatch(a, b)
    assert sim_b["position"] == pytest.approx(1.0) and sim_b["duration"] < 0.8
    assert multimatch(a[:2], a) is None  # MultiMatch needs three fixations


def test_multimatch_across_the_back_does_not_jump():
    a = _path([(170.0, 0.0, 1.0), (-170.0, 0.0, 1.0), (175.0, 5.0, 1.0)])  # 20 deg apart across +-180
    b = _path([(10.0, 0.0, 1.0), (30.0, 0.0, 1.0), (15.0, 5.0, 1.0)])  # the same shape facing forward
    sim = multimatch(a, b)
    assert sim["vector"] == pytest.approx(1.0, abs=1e-6) and sim["length"] == pytest.approx(1.0, abs=1e-6)


def spinning_trial(tmp_path):
    """A trial whose head turns at 40 deg/s throughout (never a fixation), with one instance ahead of it."""
    from hpt4m.metrics.trial import Trial

    n = 90
    t = np.arange(n) / 30.0
    yaw = 40.0 * t
    meta = {"params": {}, "fps": 30.0, "instances": [{"id": 0, "number": 1, "cls": "red_ball", "x": 2.0, "y": 0.0,
                                                      "z": 1.6, "first_seen_s": 0.0, "state": "undiscovered"}],
            "truth_objects": None, "source": "hand-made"}
    z = np.zeros(n)
    return Trial(run_dir=tmp_path, meta=meta, summary={}, config_text="", frame=np.arange(n), t=t,
                 tracked=np.ones(n, bool), yaw_deg=yaw, pitch_deg=z.copy(), gaze_speed=np.full(n, 40.0),
                 head_xyz=np.tile([0.0, 0.0, 1.6], (n, 1)), current_id=np.full(n, -1), ooi_type=[""] * n,
                 discovered=z.copy(), instances=z + 1, coverage=z.copy(), alert=np.zeros(n, bool),
                 truth_looking_at=[""] * n)


def test_a_trial_without_fixations_has_empty_metrics_and_says_so(tmp_path):
    from hpt4m.metrics import MetricParams
    from hpt4m.metrics.fixations import detect_fixations, pupil_aoi_metrics
    from hpt4m.metrics.scanpath import trial_scanpaths
    from hpt4m.report.scanpath_section import section

    trial = spinning_trial(tmp_path)
    assert detect_fixations(trial) == []
    sp = trial_scanpaths(trial)
    person = sp["people"]["1"]
    assert sp["fixation_frames"] == 0 and "no fixations" in sp["note"]
    assert person["visits"] == [] and person["total_revisits"] is None and person["stationary_entropy_bits"] is None
    rows = pupil_aoi_metrics(trial, "rec", "hand-made")
    assert len(rows) == 1 and rows[0]["aoi label"] == "red_ball #1"
    assert all(rows[0][k] is None for k in ("average fixation duration [ms]", "total fixations",
                                            "time to first fixation [ms]", "total fixation duration [ms]"))
    page = section(trial, MetricParams.of(trial), [])
    assert "No scanpath: no fixations" in page and "empty, not zero" in page
