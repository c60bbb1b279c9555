"""The trial report: built from a real run folder, rendered in headless Chromium with every request recorded
(none may leave the page), clear errors for run folders that lack files, and a report for a trial without a pose."""

from __future__ import annotations

import shutil
from pathlib import Path

import cv2
import numpy as np
import pytest

from hpt4m.errors import RunFolderError
from hpt4m.metrics import instance_metrics, load_trial, truth_check

CHROMIUM = "/usr/bin/chromium"


def _render(html_path: Path, shot: Path):
    """(requests the page made, facts read off the page) in headless Chromium; a screenshot to `shot`."""
    from playwright.sync_api import sync_playwright

    seen: list[str] = []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=["--headless", "--no-sandbox", "--disable-gpu"])
        try:
            page = browser.new_page(viewport={"width": 1200, "height": 900})

            def route(r):
                seen.append(r.request.url)
                if r.request.url.startswith("file:"):
                    r.continue_()
                else:
                    r.abort()

            page.route("**/*", route)
            page.on("request", lambda r: seen.append(r.url))
            page.goto(html_path.as_uri())
            page.wait_for_load_state("load")
            page.screenshot(path=str(shot), full_page=True)
            facts = page.evaluate("""() => ({
                h2: [...document.querySelectorAll('h2')].map(h => h.textContent),
                svgs: document.querySelectorAll('svg').length,
                imgs: [...document.images].map(i => [i.naturalWidth, i.complete, i.alt]),
                rows: document.querySelectorAll('table')[0].rows.length,
                banner: document.querySelector('.banner')?.textContent || '',
                text: document.body.innerText})""")
        finally:
            browser.close()
    return seen, facts


def test_report_renders_offline_with_every_section(search_run, tmp_path):
    report = search_run / "report.html"
    assert report.is_file()
    seen, facts = _render(report, tmp_path / "report.png")
    external = [u for u in seen if not u.startswith(("file:", "data:"))]
    assert external == []
    assert facts["h2"][:3] == ["Attention timeline", "Instances (areas of interest)", "Against the simulator's truth"]
    assert {"Head yaw and pitch", "Discovered ratio and coverage", "Camera view and top view", "Events",
            "Parameters"} <= set(facts["h2"])
    assert facts["svgs"] == 3 + 3  # timeline, head angles, progress; the scanpath strip and its two matrices (person, truth)
    assert len(facts["imgs"]) == 3 and all(w > 100 and ok for w, ok, _ in facts["imgs"])  # final, peak, top view
    trial = load_trial(search_run)
    assert facts["rows"] == 1 + len(instance_metrics(trial))
    assert "green_bottle" in facts["text"] and "instance_discovered" in facts["text"]
    shot = cv2.imread(str(tmp_path / "report.png"))
    assert shot.shape[1] == 1200 and shot.shape[0] > 2500 and shot.std() > 20


def test_first_bottle_against_truth(search_run):
    """The first bottle (dwell 4.4-7.4 s) within the issue's tolerances, by the still gaze line."""
    check = truth_check(load_trial(search_run))
    row = next(o for o in check["objects"] if o["name"] == "bottle_1")
    assert row["truth"]["dwell_s"] == pytest.approx(3.0, abs=0.05) and row["truth"]["visits"] == 1
    assert row["instance"] is not None
    assert abs(row["dwell_error_s"]) <= 0.5
    assert abs(row["first_attention_error_s"]) <= 0.5
    assert row["visits_error"] == 0


def test_missing_and_older_files_are_named(search_run, tmp_path):
    from hpt4m_app.cli import main

    run = tmp_path / "run"
    shutil.copytree(search_run, run)
    (run / "attention.csv").unlink()
    (run / "trial.json").unlink()
    with pytest.raises(RunFolderError, match=r"missing attention\.csv .*trial\.json .*older hpt4m"):
        load_trial(run)
    assert main(["report", str(run)]) == 2
    with pytest.raises(RunFolderError, match="not a folder"):
        load_trial(tmp_path / "nowhere")
    shutil.copytree(search_run, tmp_path / "run2")
    (tmp_path / "run2" / "summary.json").unlink()
    with pytest.raises(RunFolderError, match=r"missing summary\.json"):
        load_trial(tmp_path / "run2")


def test_report_verb_writes_where_asked(search_run, tmp_path):
    from hpt4m_app.cli import main

    out = tmp_path / "r" / "page.html"
    assert main(["report", str(search_run), "--out", str(out), "--attention", "current", "--json", str(tmp_path / "m.json")]) == 0
    assert out.read_text().startswith("<!doctype html>") and (tmp_path / "m.json").stat().st_size > 100


def test_a_trial_without_any_pose_still_gets_a_report(tmp_path):
    """An image folder has no ground truth, so with --pose truth no frame has a head pose."""
    from hpt4m_app.cli import main

    src = tmp_path / "frames"
    (src / "color").mkdir(parents=True)
    (src / "depth").mkdir()
    rng = np.random.default_rng(0)
    for i in range(6):
        cv2.imwrite(str(src / "color" / f"{i:04d}.png"), rng.integers(0, 255, (120, 160, 3), dtype=np.uint8))
        cv2.imwrite(str(src / "depth" / f"{i:04d}.png"), np.full((120, 160), 1500, np.uint16))
    out = tmp_path / "run"
    assert main(["process", str(src), "--out", str(out), "--pose", "truth", "--report"]) == 0
    seen, facts = _render(out / "report.html", tmp_path / "empty.png")
    assert [u for u in seen if not u.startswith(("file:", "data:"))] == []
    assert "No head pose in any of the 6 frames" in facts["banner"]


def test_process_lists_what_its_exporters_wrote(search_run):
    import json

    summary = json.loads((search_run / "summary.json").read_text())
    for f in ("attention.csv", "trial.json", "camera_last.png", "thermal_peak.ply", "trial.mcap", "trial.mp4"):
        assert f in summary["files"] and (search_run / f).is_file()
    assert (search_run / "report.html").is_file()  # written after summary.json, which it reads
    assert summary["video"]["frames"] == 240 and summary["mcap"]["messages"]["/camera/image"] == 240


def test_one_numbering_in_every_output(search_run):
    """instances.csv, events.jsonl, trial.json, the metrics rows, the report, the MCAP labels and events name each
    instance by the same "CLASS #N" (N its 1-based number in its class, not the map-wide id)."""
    import csv
    import json

    from mcap.reader import make_reader

    with open(search_run / "instances.csv", newline="") as fh:
        csv_names = {int(r["id"]): f"{r['cls']} #{r['number']}" for r in csv.DictReader(fh)}
    assert len(csv_names) >= 2 and sorted(int(n.rsplit("#", 1)[1]) for n in csv_names.values()) == list(
        range(1, len(csv_names) + 1))
    trial = json.loads((search_run / "trial.json").read_text())
    json_names = {i["id"]: f"{i['cls']} #{i['number']}" for i in trial["instances"] if i["of_type"]}
    assert json_names == csv_names
    rows = {r["id"]: r["name"] for r in instance_metrics(load_trial(search_run)) if r["of_type"]}
    assert rows == csv_names
    events = [json.loads(ln) for ln in (search_run / "events.jsonl").read_text().splitlines()]
    named = [e for e in events if e["event"] == "instance_discovered"] + [
        u for e in events if e.get("alert") for u in e["undiscovered"]]
    assert named and all(csv_names[e["id"]] == f"{e['cls']} #{e['number']}" for e in named)
    page = (search_run / "report.html").read_text()
    assert all(n in page for n in csv_names.values())
    labels = set()
    with open(search_run / "trial.mcap", "rb") as fh:
        for schema, channel, message in make_reader(fh).iter_messages(topics=["/ooi"]):
            from tests.export.test_mcap_video import _decoder

            for ent in _decoder(schema).FromString(message.data).entities:
                labels |= {t.text.rsplit(" (", 1)[0] for t in ent.texts}
    assert set(csv_names.values()) <= labels and not any(f"#{i} " in " ".join(labels) for i in (0,))


def test_truth_rows_precision_recall_and_why_no_alert(search_run):
    """Every truth object has a row (the bottles the subject has not looked at yet too), the discoveries' precision
    and recall against truth are stated, and "alerts 0" says that the run ended with the subject still in view."""
    from hpt4m.report import render_report

    trial = load_trial(search_run)
    check = truth_check(trial)
    assert [o["name"] for o in check["objects"]] == [o["name"] for o in trial.meta["truth_objects"]]
    assert any(not o["attended"] for o in check["objects"])  # 8 s: the later bottles are not looked at yet
    sr = check["search"]
    assert sr["true_type"] == "green_bottle" and 0.0 <= sr["precision"] <= 1.0 and 0.0 <= sr["recall"] <= 1.0
    page = render_report(search_run)
    assert all(f"<td>{o['name']}</td>" in page for o in trial.meta["truth_objects"])
    assert "precision <b>" in page and "recall <b>" in page
    assert "0: the run ended with the subject still in view" in page
    assert trial.truth_yaw_deg is not None and np.isfinite(trial.truth_yaw_deg).all()  # the head plot's truth line
