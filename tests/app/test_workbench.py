"""The workbench's engine thread without a browser: what a live parameter change does to the OOI stage."""

from __future__ import annotations

from hpt4m.ooi.onnx_model import OnnxClassifier
from hpt4m.sources import open_source

from .conftest import make_config, wait_for


def test_a_classifier_switch_keeps_the_ooi_map_and_other_ooi_changes_rebuild_it(tmp_path):
    from hpt4m_app.workbench import Workbench

    src = open_source("synthetic:search-room", width=320, height=240)  # 160 px: no candidates
    with Workbench(make_config(tmp_path), src, port=0) as wb:
        wb.session.playback.set_speed(8.0)
        stage = wait_for(lambda: (s := wb.session.engine.ooi).map.ooi_type is not None and s.map.instances_all and s, 120,
                         "the OOI type and its first instances")
        wb.session.playback.pause()
        kept = ([i.id for i in stage.map.instances_all], stage.map.ooi_type, dict(stage.map.evidence))
        assert wb.session.set_param("ooi.classifier", "onnx") is None
        wait_for(lambda: wb.session.applied.get("ooi.classifier") == "onnx", 30, "the engine thread to apply onnx")
        assert wb.session.engine.ooi is stage and isinstance(stage.classifier, OnnxClassifier)  # swapped, not rebuilt
        assert stage.searcher.classifier is stage.classifier
        assert ([i.id for i in stage.map.instances_all], stage.map.ooi_type, dict(stage.map.evidence)) == kept
        assert not any("OOI stage rebuilt" in e.text for e in wb.session.events.newest_first(system=True))
        # a setting the stage reads once still builds it again, with the classifier just chosen
        assert wb.session.set_param("ooi.search_every", 4) is None
        # the stage is swapped in before the rebuild is logged: wait for the log line, then look at the stage
        wait_for(lambda: any("OOI stage rebuilt (ooi.search_every = 4)" in e.text
                             for e in wb.session.events.newest_first(system=True)), 30, "the OOI stage to be rebuilt")
        assert wb.session.engine.ooi is not stage
        assert isinstance(wb.session.engine.ooi.classifier, OnnxClassifier) and not wb.session.engine.ooi.map.instances_all
