"""The study report in headless Chromium: per-metric plots of every trial, the tests, and the note on a condition
with one trial; no request leaves the page."""

from __future__ import annotations

import csv

import cv2

from tests.metrics.study_scenes import results_rows
from tests.report.test_report import _render


def test_study_report_in_chromium(tmp_path):
    from hpt4m_app.cli import main

    rows = results_rows({"short": [1.3, 1.6, 1.7, 1.4, 1.5, 1.65], "long": [2.8, 3.1, 3.2, 2.9, 3.0, 3.15],
                         "pilot": [2.0]})
    fields = list(dict.fromkeys(k for r in rows for k in r))
    with open(tmp_path / "trials.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=fields, lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    assert main(["study", str(tmp_path), "--by", "condition"]) == 0
    seen, facts = _render(tmp_path / "study.html", tmp_path / "study.png")
    assert [u for u in seen if not u.startswith(("file:", "data:"))] == []
    # the metrics some trial measured: dwell and mean visit (instance rows), duration and scanpath visits
    assert facts["svgs"] == 4 and facts["h2"][0] == "Every trial, per metric"
    assert "pilot: one trial, so it is described but not tested" in facts["banner"]
    text = facts["text"]
    assert "Welch t-test (short vs long)" in text and "(p < 0.05)" in text
    assert "pilot: one trial, described but not tested" in text
    assert "HPT4M study: 13 trials by condition" in text and "long\n6 trials" in text and "pilot\n1 trial\n" in text
    shot = cv2.imread(str(tmp_path / "study.png"))
    assert shot.shape[1] == 1200 and shot.shape[0] > 1500 and shot.std() > 20
