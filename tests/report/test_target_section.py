"""The report's 3D-target and saliency sections on a real run (the search room's first bottle), before and after
`eval target` / `eval thermal` wrote their figures into the run folder."""

from __future__ import annotations

import json
import shutil

import pytest

from hpt4m.evaluation.target import evaluate_target
from hpt4m.evaluation.thermal import evaluate_thermal
from hpt4m.report.html import render_report
from hpt4m.sim import Simulator, load_scene
from hpt4m_app.cli import main
from hpt4m_app.settings import load_app_config


def test_sections_show_the_figures_saved_in_the_run_folder(search_run, tmp_path):
    run = tmp_path / "run"
    shutil.copytree(search_run, run)
    sim = Simulator(load_scene("search-room"), width=160)
    cfg = load_app_config(None)
    target = evaluate_target((sim.frame(i) for i in range(40)), cfg, poses=("truth",))
    (run / "target.json").write_text(json.dumps(target))
    thermal = evaluate_thermal((sim.frame(i) for i in range(40)), cfg, pose="truth", occlusions=("visibility", "none"),
                               saliency_every=10, modes=("thermal",))
    (run / "thermal_eval.json").write_text(json.dumps(thermal))
    page = render_report(run)
    roi = target["pose"]["truth"]["roi"]
    assert f"<td class=l>truth</td><td class=l>attended ROI's centre</td><td>{roi['frames']}</td>" in page
    sal = thermal["saliency"]
    assert sal["samples"] > 0  # the subject dwells on the first bottle from the start
    nss = sal["maps"]["none"]["thermal"]["NSS"]
    assert "<td class=l>none / thermal</td>" in page and f"<td>{nss:.3f}</td>" in page
    assert "centre prior (no tracking)" in page and "KL (lower better)" in page


@pytest.mark.slow
def test_sections_say_how_to_add_figures_then_show_them(search_run, tmp_path):
    run = tmp_path / "run"
    shutil.copytree(search_run, run)  # the shared run stays as it is for the other report tests
    page = render_report(run)
    assert "<h2>3D attention target</h2>" in page and "hpt4m eval target synthetic:search-room --json" in page
    assert "<h2>Saliency of the map</h2>" in page and "hpt4m eval thermal synthetic:search-room --json" in page
    assert main(["eval", "target", "synthetic:search-room", "--frames", "90", "--pose", "truth",
                 "--json", str(run / "target.json")]) == 0
    assert main(["eval", "thermal", "synthetic:search-room", "--frames", "90", "--pose", "truth", "--occlusion",
                 "visibility", "--mode", "thermal", "--saliency-every", "15", "--json", str(run / "thermal_eval.json")]) == 0
    res = json.loads((run / "target.json").read_text())
    page = render_report(run)
    hit = res["pose"]["truth"]["gaze_hit"]
    assert hit["frames"] > 0  # the subject dwells on the bottle from the start
    median_cm = "–" if hit["median_m"] is None else f"{hit['median_m'] * 100:.1f}"
    assert f"<td class=l>truth</td><td class=l>gaze's first surface</td><td>{hit['frames']}</td>" in page
    assert f"<td>{median_cm}</td>" in page and "0.307 m and 19.8°" in page
    assert "visibility / thermal" in page and "centre prior (no tracking)" in page
    assert "No 3D target figures" not in page and "No saliency figures" not in page
