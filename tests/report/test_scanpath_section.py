"""The scanpath in a real run (the search room's first bottle, 8 s): trial.json's scanpath against the truth,
aoi_metrics.csv with Pupil Cloud's columns, and the report's section in Chromium."""

from __future__ import annotations

import csv
import json

from tests.report.test_report import _render


def test_trial_json_scanpath_matches_truth(search_run):
    sp = json.loads((search_run / "trial.json").read_text())["scanpath"]
    person = sp["people"]["1"]
    assert [v["aoi"] for v in person["visits"]] and sp["order"]["exact"]
    assert sp["order"]["truth_sequence"] == ["bottle_1"] == sp["order"]["sequence_as_truth"]
    (mine,), (true,) = person["visits"], sp["truth"]["visits"]
    assert abs(mine["start_s"] - true["start_s"]) <= 0.5 and abs(mine["duration_s"] - true["duration_s"]) <= 0.5
    assert person["transition_counts"] == [[0]] and person["total_revisits"] == 0
    assert person["stationary_entropy_bits"] == 0.0 and person["stationary_entropy_norm"] is None  # one AOI
    assert sp["multimatch_vs_truth"] is None  # one visit: MultiMatch needs three


def test_aoi_metrics_csv_has_pupil_cloud_columns(search_run):
    from hpt4m.metrics.fixations import PUPIL_AOI_METRICS_COLUMNS

    with open(search_run / "aoi_metrics.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert tuple(rows[0]) == PUPIL_AOI_METRICS_COLUMNS == (
        "label id", "recording id", "recording name", "aoi label", "average fixation duration [ms]", "total fixations",
        "time to first fixation [ms]", "total fixation duration [ms]")
    sp = json.loads((search_run / "trial.json").read_text())["scanpath"]["people"]["1"]
    looked = {r["aoi label"]: r for r in rows}[sp["visits"][0]["aoi"]]
    assert int(looked["total fixations"]) >= 1
    assert abs(float(looked["time to first fixation [ms]"]) / 1000 - sp["visits"][0]["start_s"]) <= 0.5
    assert abs(float(looked["total fixation duration [ms]"]) / 1000 - sp["visits"][0]["duration_s"]) <= 0.5
    others = [r for r in rows if r is not looked]
    assert all(r["total fixations"] == "0" and r["time to first fixation [ms]"] == "" for r in others)
    assert all(r["recording name"] == "synthetic:search-room" for r in rows)


def test_report_scanpath_section(search_run, tmp_path):
    _, facts = _render(search_run / "report.html", tmp_path / "report.png")
    assert "Scanpath and transitions" in facts["h2"]
    assert "Visit order against the truth: reproduced exactly" in facts["text"]
    assert "Krejtz et al. (2015)" in facts["text"]
