"""Studies: manifests, the per-trial table, the tests between conditions against scipy's Welch t-test, a one-trial
condition, and (slow) 12 simulated trials in two dwell conditions through `batch` + `study`."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from hpt4m.errors import ConfigError
from hpt4m.metrics.study import between_conditions, compare, read_manifest, trial_table
from tests.metrics.study_scenes import results_rows


def test_manifest_csv_and_yaml(tmp_path):
    (tmp_path / "a.yaml").write_text("x")
    (tmp_path / "m.csv").write_text("participant,trial,condition,age\nP1,a.yaml,short,31\nP2,synthetic:two-balls,long,\n")
    rows = read_manifest(tmp_path / "m.csv")
    assert rows == [{"row": 1, "trial": str((tmp_path / "a.yaml").resolve()), "participant": "P1", "condition": "short",
                     "age": "31"},
                    {"row": 2, "trial": "synthetic:two-balls", "participant": "P2", "condition": "long", "age": ""}]
    (tmp_path / "m.yaml").write_text("trials:\n  - {trial: a.yaml, participant: P1, condition: short}\n")
    assert read_manifest(tmp_path / "m.yaml")[0]["trial"] == str((tmp_path / "a.yaml").resolve())
    (tmp_path / "bad.csv").write_text("participant,condition\nP1,short\n")
    with pytest.raises(ConfigError, match="no trial column; expected one of trial, path, source"):
        read_manifest(tmp_path / "bad.csv")
    with pytest.raises(ConfigError, match="no such file"):
        read_manifest(tmp_path / "none.csv")


def test_welch_t_test_matches_scipy_with_effect_size_and_ci():
    from scipy import stats

    short, long_ = [1.3, 1.6, 1.7, 1.4, 1.5, 1.65], [2.8, 3.1, 3.2, 2.9, 3.0, 3.15]
    trials, left = trial_table(results_rows({"short": short, "long": long_}), "condition")
    assert left == [] and len(trials) == 12
    assert trials[0]["mean_visit_s"] == pytest.approx(1.3) and trials[0]["dwell_s"] == pytest.approx(2.6)
    assert trials[0]["head_still"] is None  # an empty cell is not measured, not zero
    m = {x["metric"]: x for x in compare(trials, "condition")}
    t = m["mean_visit_s"]["test"]
    ref = stats.ttest_ind(short, long_, equal_var=False)
    assert t["statistic"] == pytest.approx(ref.statistic) and t["p"] == pytest.approx(ref.pvalue)
    assert t["p"] < 0.05 and t["difference"] == pytest.approx(np.mean(short) - np.mean(long_))
    ci = t["ci95"]
    assert ci[0] < t["difference"] < ci[1] < 0  # the CI of short - long excludes 0
    sd = np.sqrt((np.var(short, ddof=1) + np.var(long_, ddof=1)) / 2)
    assert abs(t["effect_size"]) == pytest.approx(abs(np.mean(short) - np.mean(long_)) / sd, rel=1e-6)  # Cohen's d
    assert m["mean_visit_s"]["conditions"]["long"]["mean"] == pytest.approx(np.mean(long_))
    assert "head_still" not in m  # nobody measured it
    assert m["duration_s"]["test"]["test"] is None and "same value" in m["duration_s"]["test"]["note"]


def test_a_one_trial_condition_is_described_not_tested():
    trials, _ = trial_table(results_rows({"a": [1.0, 1.2, 1.1], "b": [2.0]}), "condition")
    m = {x["metric"]: x for x in compare(trials, "condition")}["mean_visit_s"]
    assert m["conditions"]["b"]["n"] == 1 and m["conditions"]["b"]["mean"] == pytest.approx(2.0)
    assert m["conditions"]["b"]["sd"] is None
    assert m["test"]["test"] is None and m["test"]["p"] is None
    assert "b: one trial, described but not tested" in m["test"]["note"]
    three = between_conditions({"a": [1.0, 1.2, 1.1], "b": [2.0], "c": [3.0, 3.3, 3.1]})
    assert three["test"].startswith("Welch t-test (a vs c)") and "b: one trial" in three["note"]


def test_failed_trials_are_left_out_with_why():
    rows = results_rows({"a": [1.0, 1.1]}) + [{"trial": "gone", "condition": "a", "status": "failed",
                                              "error": "manifest row 3: trial x does not exist"}]
    trials, left = trial_table(rows, "condition")
    assert [t["trial"] for t in trials] == ["a_0", "a_1"]
    assert left == [{"trial": "gone", "why": "failed: manifest row 3: trial x does not exist"}]
    with pytest.raises(ConfigError, match="--by group: trials.csv has no such column"):
        trial_table(rows, "group")
    with pytest.raises(ConfigError, match="--metric age: not a metric a study compares; known: dwell_s, "):
        compare(trial_table(rows, "condition")[0], "condition", ["mean_visit_s", "age"])


@pytest.mark.slow
@pytest.mark.timeout(1800)  # 12 trials of 14 s: 8-15 min on a loaded 2-core machine
def test_study_of_twelve_simulated_trials_finds_the_dwell_difference(tmp_path):
    """6 participants x 2 conditions (1.5 s and 3.0 s dwells, each participant +-0.2 s), the whole pipeline."""
    from hpt4m_app.cli import main
    from tests.metrics.study_scenes import write_study

    manifest = write_study(tmp_path / "study", 6)
    out = tmp_path / "out"
    assert main(["batch", "--manifest", str(manifest), "--out", str(out), "--workers", "2", "--pose", "truth"]) == 0
    assert main(["study", str(out), "--by", "condition"]) == 0
    doc = json.loads((out / "study.json").read_text())
    m = {x["metric"]: x for x in doc["metrics"]}["mean_visit_s"]
    assert m["conditions"]["short"]["n"] == 6 and m["conditions"]["long"]["n"] == 6
    assert m["test"]["p"] < 0.05
    assert m["conditions"]["long"]["mean"] > m["conditions"]["short"]["mean"]
    with open(out / "trials.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert {r["participant"] for r in rows} == {f"P{k}" for k in range(1, 7)}
    assert "study.html" in {p.name for p in out.iterdir()}


def test_small_study_end_to_end_with_one_trial_per_condition(tmp_path):
    """One 4 s participant per condition through `batch --manifest` and `study`: each condition described, no test,
    and the page says why (the 12-trial version is the slow test above)."""
    from hpt4m_app.cli import main
    from tests.metrics.study_scenes import write_study

    manifest = write_study(tmp_path / "study", 1, duration=4.0)
    out = tmp_path / "out"
    assert main(["batch", "--manifest", str(manifest), "--out", str(out), "--sequential", "--pose", "truth"]) == 0
    assert main(["study", str(out), "--metric", "mean_visit_s", "--metric", "scanpath_visits"]) == 0
    doc = json.loads((out / "study.json").read_text())
    assert [m["metric"] for m in doc["metrics"]] == ["mean_visit_s", "scanpath_visits"]
    m = doc["metrics"][0]
    assert m["conditions"]["short"]["n"] == m["conditions"]["long"]["n"] == 1
    assert m["test"]["test"] is None and "short: one trial, described but not tested" in m["test"]["note"]
    assert m["conditions"]["long"]["mean"] > m["conditions"]["short"]["mean"]  # 3.0 s and 1.5 s dwells
    page = (out / "study.html").read_text()
    assert "one trial, so it is described but not tested" in page


def test_scanpath_similarity_within_and_across_conditions(tmp_path):
    from hpt4m.metrics.study import scanpath_similarity

    def trial(name, durations):
        visits = [{"aoi": f"o{k % 3}", "yaw_deg": [10.0, -15.0, 30.0][k % 3], "pitch_deg": 20.0, "duration_s": d}
                  for k, d in enumerate(durations)]
        (tmp_path / name).mkdir()
        (tmp_path / name / "trial.json").write_text(json.dumps({"scanpath": {"people": {"1": {"visits": visits}}}}))

    trial("a1", [1.5, 1.5, 1.5, 1.5])
    trial("a2", [1.5, 1.5, 1.5, 1.5])
    trial("b1", [3.0, 3.0, 3.0, 3.0])
    trial("b2", [3.0, 3.0])  # too short for MultiMatch: in no pair
    trials = [{"trial": n, "condition": n[0]} for n in ("a1", "a2", "b1", "b2")]
    sim = {(x["a"], x["b"]): x for x in scanpath_similarity(tmp_path, trials, "condition")}
    assert set(sim) == {("a", "a"), ("a", "b")} and sim[("a", "a")]["pairs"] == 1 and sim[("a", "b")]["pairs"] == 2
    assert all(sim[("a", "a")][d] == pytest.approx(1.0) for d in ("vector", "direction", "length", "position", "duration"))
    assert sim[("a", "b")]["position"] == pytest.approx(1.0) and sim[("a", "b")]["duration"] < 0.8
