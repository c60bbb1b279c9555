"""The MCAP exporter's /events channel, with a run that raises events: the 36-frame export test's run raises none,
so its `len(/events) == n_events` reads 0 == 0 and an exporter that dropped the channel would pass it."""

from __future__ import annotations

import json

import numpy as np

from hpt4m.config import load_config
from hpt4m.engine import Engine
from hpt4m.export.base import ExportContext
from hpt4m.export.mcap import McapExporter
from hpt4m.ooi.instance_map import MapParams, OOIMap
from hpt4m.sources import open_source

N = 12


def _type_found_events(fps: float) -> list:
    """Real events of the OOI map: a 1.3 s confident dwell on `drill` makes it the subject's type (TypeFound)."""
    from hpt4m.ooi.slice_search import LevelResult, SliceSearchResult
    from hpt4m.types import ROI

    m = OOIMap(MapParams(dwell_time=1.0))
    m.add_candidates([], 0.0)
    roi = ROI((0, 0, 10, 10), np.ones((10, 10), bool), np.array([1.5, 2.3, 0.9]), 1.0, 20, 40.0)
    for i in range(40):
        lv = LevelResult(40.0, roi, {"drill": 0.8, "background": 0.2})
        m.add_search(SliceSearchResult(i, i / fps, [lv], best_level=40.0, best_class="drill", best_score=0.8))
    return list(m.events)


def test_the_runs_events_reach_the_events_channel(tmp_path):
    from mcap.reader import make_reader

    cfg = load_config(overrides={"thermal": {"pose": "truth"}, "ooi": {"search_mode": "sync"}})
    engine = Engine(cfg)
    raised = []
    try:
        with open_source("synthetic:two-balls", width=160, height=120) as src:
            ctx = ExportContext(out_dir=tmp_path, config=engine.config, source="synthetic:two-balls", fps=src.fps,
                                engine=engine, options={"path": str(tmp_path / "t.mcap")})
            exporter = McapExporter(ctx)
            events = _type_found_events(src.fps)
            assert [e.event for e in events] == ["ooi_type"]
            for k, f in enumerate(src):
                if k >= N:
                    break
                r = engine.step(f)
                assert r.ooi is not None
                if k == 7:  # the map's event raised at this frame, as the OOI stage hands it on
                    r.ooi.events.extend(events)
                raised += [(f.timestamp, e) for e in r.ooi.events]
                exporter.write(r)
            exporter.close({"frames": N})
    finally:
        engine.close()
    assert len(raised) >= 1
    with open(tmp_path / "t.mcap", "rb") as fh:
        logged = [(c.topic, s.name, m) for s, c, m in make_reader(fh).iter_messages() if c.topic == "/events"]
    assert len(logged) == len(raised)
    assert all(name == "foxglove.Log" for _, name, _ in logged)
    from tests.export.test_mcap_video import _decoder

    with open(tmp_path / "t.mcap", "rb") as fh:
        for schema, channel, message in make_reader(fh).iter_messages(topics=["/events"]):
            log = _decoder(schema).FromString(message.data)
            body = json.loads(log.message) if log.message.startswith("{") else log.message
            assert "drill" in str(body)
            assert message.log_time == round(raised[0][0] * 1e9)
