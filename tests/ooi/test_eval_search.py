"""Search / clustered evaluation: truth from per-frame looking_at, matching, metrics; a short real run."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hpt4m.config import Config
from hpt4m.evaluation.clustered import Episode, Sample, clustered_metrics, episodes_from_truth, format_table
from hpt4m.evaluation.search import TruthRecord, match_instances, run_search, search_metrics, truth_discoveries
from hpt4m.sources import open_source

FPS = 30.0


def records(spec: list[tuple[int, str | None, bool]]) -> list[TruthRecord]:
    """(frames, looking_at, visible) runs -> per-frame records at 30 fps."""
    out, i = [], 0
    for n, name, vis in spec:
        for _ in range(n):
            out.append(TruthRecord(i / FPS, name, {"a": vis if name == "a" else True, "b": True, "h": False}, True))
            i += 1
    return out


def test_truth_needs_one_second_in_view():
    recs = records([(20, "a", True), (5, None, True), (29, "a", True), (40, "b", True), (60, "a", False), (60, "h", True)])
    disc = truth_discoveries(recs, dwell=1.0)
    assert set(disc) == {"b"}  # a: 0.67 s then 0.97 s, then out of view; h never visible
    assert truth_discoveries(records([(30, "a", True)]), dwell=1.0) == {"a": pytest.approx(29 / FPS)}


def test_match_instances_by_radius():
    pred = [np.array([0, 0, 0.0]), np.array([1, 0, 0.0]), np.array([5, 5, 5.0])]
    truth = [np.array([1.1, 0, 0.0]), np.array([0.05, 0, 0.0])]
    assert match_instances(pred, truth, 0.3) == {0: 1, 1: 0}
    assert match_instances(pred, truth, 0.01) == {}


def test_clustered_metrics_and_table():
    lv = (100.0, 60.0, 20.0)

    def s(target, ss, s100, inst, scores):
        return Sample(0, target, {"slice_search": ss, "slice_100": s100, "instant_roi": inst}, scores, 60.0)

    sc = {100.0: {"drill": 0.4, "green_cup": 0.5}, 60.0: {"drill": 0.8, "green_cup": 0.1}, 20.0: {"drill": 0.5, "green_cup": 0.2}}
    e1 = Episode("drill", "drill", 0, 4, [s("drill", "drill", "green_cup", "green_cup", sc)] * 3)
    e2 = Episode("cup", "green_cup", 5, 9, [s("green_cup", "green_cup", "green_cup", "drill", sc)])
    m = clustered_metrics([e1, e2, Episode("x", "paddle", 10, 11)], lv)
    assert m["episodes"] == 2
    assert m["accuracy"] == {"slice_search": 1.0, "slice_100": 0.5, "instant_roi": 0.0}
    assert m["table"]["drill"]["drill"] == {"100": 0.4, "60": 0.8, "20": 0.5}
    txt = format_table(m["table"]["drill"], lv, "drill")
    assert txt.splitlines()[0].split()[-3:] == ["20%", "60%", "100%"] and "0.8000" in txt
    eps = episodes_from_truth([(0.0, "a"), (1.0, "a"), (2.5, "a"), (3.0, None), (4.0, "b"), (4.5, "b")], min_dwell=2.0)
    assert eps == [("a", 0.0, 2.5)]
    assert m["current_instance"] is None  # no stage frames recorded


def test_current_instance_metrics_count_the_stage_frames():
    e1 = Episode("drill", "drill", 0, 4, current=["drill", "drill", "red_ball", None])
    e2 = Episode("cup", "green_cup", 5, 9, current=["green_cup"] * 4)
    m = clustered_metrics([e1, e2], (100.0,))
    assert m["current_instance"] == {"frames": 8, "target": 0.75, "other": 0.125, "none": 0.125}


@pytest.mark.slow
def test_search_run_finds_the_type_and_the_first_bottle():
    """The first 240 frames of the search room (the dwell on bottle_1): type, one discovery, all instances."""
    cfg = Config()
    cfg.thermal.pose = "truth"
    cfg.thermal.stride = 2
    cfg.camera.depth_max = 6.0
    cfg.ooi.candidate_stride = 1
    cfg.ooi.candidate_every = 1000  # one candidate pass (the camera is static)
    with open_source("synthetic:search-room", width=320, height=240, sensor={"range": {"max_range": 6.0}}) as src:
        run = run_search(src, cfg, frames=240)
    m = search_metrics(run.stage, run.records, run.objects, dwell=1.0, radius=0.3)
    assert m["ooi_type"] == "green_bottle" and m["type_right"]
    assert m["truth_discoveries"].keys() == {"bottle_1"}
    assert m["precision"] == 1.0 and m["recall"] == 1.0
    assert m["instances"] == 4 and m["instances_matched"] == 4
    kinds = [e.event for e in run.stage.map.events]
    assert kinds[:2] == ["ooi_type", "instance_discovered"]
    json.dumps(m)  # plain data


@pytest.mark.parametrize("masked_cfg, flags, expected", [(False, [], False), (True, [], True), (True, ["--no-mask"], False)])
def test_eval_clustered_reports_the_masking_it_used(tmp_path, masked_cfg, flags, expected):
    import json

    from hpt4m_app.cli import main

    cfg = tmp_path / "c.yaml"
    cfg.write_text(f"ooi:\n  search_masked: {str(masked_cfg).lower()}\n")
    out = tmp_path / "cl.json"
    assert main(["--config", str(cfg), "eval", "clustered", "synthetic:clustered", "--frames", "2", "--classifier",
                 "classic", "--json", str(out), *flags]) == 0
    assert json.loads(out.read_text())["masked"] is expected
