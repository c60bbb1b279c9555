"""The workbench puts each frame its source skips into the events log (a real server, no browser)."""

from __future__ import annotations

from hpt4m_app.workbench import Workbench
from tests.sources.conftest import write_tum

from .conftest import make_config, wait_for


def test_a_truncated_frame_shows_in_the_events(tmp_path):
    tum = write_tum(tmp_path / "tum", n=6)
    victim = sorted((tum / "rgb").iterdir())[2]
    victim.write_bytes(victim.read_bytes()[:100])
    wb = Workbench(make_config(tmp_path), str(tum), port=0).start()
    try:
        line = wait_for(lambda: next((e for e in wb.session.events.newest_first() if "skipped" in e.text), None), 60,
                        "the skipped-frame event")
        assert line.kind == "alert" and line.text == f"frame 2 skipped: {victim}: colour image missing or corrupt"
        assert "frame 2 skipped" in wb.session.events.as_markdown()
        laps = wb.session.frames_processed
        wait_for(lambda: wb.session.frames_processed > laps + 12, 60, "two more laps of the looping folder")
        assert sum("skipped" in e.text for e in wb.session.events.newest_first()) == 1  # said once, not every lap
    finally:
        wb.stop()
