"""eval search / eval clustered --live: the OOI stage run by the workbench itself (threads, pacing, real time)."""

from __future__ import annotations

import json

import pytest

from hpt4m_app.cli import main
from hpt4m_app.live import live_clustered, live_search
from hpt4m.errors import HPT4MError
from hpt4m.evaluation.clustered import LIVE_METHODS, clustered_metrics
from hpt4m.evaluation.search import search_metrics
from hpt4m.ooi.stage import OOIStage
from hpt4m.sources import open_source

from .conftest import make_config


def test_live_search_plays_every_frame_through_the_workbench(tmp_path):
    cfg = make_config(tmp_path)
    with open_source("synthetic:search-room", width=160, height=120) as src:
        run = live_search(src, cfg, frames=90, timeout=240)
    assert run.frames == 90 and len(run.records) == 90  # paced, but no frame skipped
    assert [r.t for r in run.records] == sorted(r.t for r in run.records)
    assert isinstance(run.stage, OOIStage) and run.stage.mode == "async"  # the stage serve builds, not a sync one
    assert run.summary["mode"] == "live" and run.summary["source_seconds"] == pytest.approx(89 / 30.0, abs=0.01)
    assert run.summary["searches"] == len(run.searches) > 0 and run.summary["searches_dropped"] == 0
    assert all(s.frame_index < 90 for s in run.searches)
    m = search_metrics(run.stage, run.records, run.objects)
    assert m["instances"] == len(run.stage.map.instances) and m["targets"] in (0, 4)


def test_live_refuses_a_frame_step(tmp_path):
    with open_source("synthetic:two-balls", width=160, height=120) as src, pytest.raises(HPT4MError, match="--step"):
        live_search(src, make_config(tmp_path), frames=5, step=2)


def test_eval_search_live_writes_the_figures_with_the_run(tmp_path):
    out = tmp_path / "s.json"
    assert main(["eval", "search", "synthetic:search-room", "--live", "--frames", "30", "--width", "160",
                 "--pose", "truth", "--json", str(out)]) == 0
    m = json.loads(out.read_text())
    assert m["mode"] == "live" and m["frames"] == 30 and m["searches_dropped"] == 0
    assert m["engine_fps"] > 0 and {"precision", "recall", "hidden_flagged", "type_right"} <= set(m)


def test_live_clustered_judges_the_stage_from_its_own_searches(tmp_path):
    cfg = make_config(tmp_path)
    cfg.ooi.classifier = "classic"
    with open_source("synthetic:clustered", width=160, height=120) as src:
        episodes, run = live_clustered(src, cfg, frames=100, min_dwell=1.0, settle=0.5, timeout=240)
    assert run.frames == 100
    m = clustered_metrics(episodes, [100.0, 80.0, 60.0, 40.0, 20.0], LIVE_METHODS)
    assert m["accuracy"]["instant_roi"] is None  # not run live: not reported as 0
    for e in episodes:
        assert e.end - e.start >= 1.0
        assert all(e.start + 0.5 <= s.frame_index / 30.0 <= e.end + 1e-6 for s in e.samples)


def test_eval_clustered_live_reports_no_instant_roi_column(tmp_path, capsys):
    out = tmp_path / "c.json"
    assert main(["eval", "clustered", "synthetic:clustered", "--live", "--frames", "40", "--width", "160",
                 "--classifier", "classic", "--pose", "truth", "--json", str(out)]) == 0
    m = json.loads(out.read_text())
    assert m["mode"] == "live" and m["accuracy"]["instant_roi"] is None and m["searches_dropped"] == 0
    assert "instant_roi -" in capsys.readouterr().out
    assert main(["eval", "clustered", "synthetic:clustered", "--live", "--reset-each-dwell", "--json", str(out)]) == 2
    assert "--reset-each-dwell" in capsys.readouterr().err
