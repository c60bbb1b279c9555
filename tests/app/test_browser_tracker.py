"""The workbench with the tracker driving the map (thermal.pose: tracked) in a real headless Chromium: the
status panel shows the tracker's own detail lines, and the Tracker dropdown, whose choices are the tracker
registry's, switches the engine's tracker."""

from __future__ import annotations

import pytest

from hpt4m.tracking import tracker_names

from .conftest import open_page, running_workbench, wait_for

pytestmark = pytest.mark.browser


@pytest.fixture(scope="module")
def tracked_workbench(tmp_path_factory):
    # the tracker drives the map here (the shared fixture's default is the true pose)
    with running_workbench(tmp_path_factory.mktemp("wb-tracked"), scene="synthetic:yaw-sweep", width=640, height=480,
                           overrides={"thermal": {"pose": "tracked"}, "ooi": {"stage": False}},
                           first_update_s=120, decimation=2) as wb:
        assert wb.session.live.config().thermal.pose == "tracked"
        yield wb


def _status(wb) -> str:
    return next(iter(wb.pages.values())).status.text.content


def test_status_shows_the_helmet_detail_and_the_dropdown_switches_tracker(browser, tracked_workbench):
    wb = tracked_workbench
    page = open_page(browser, wb)
    try:
        # the helmet tracker's detail line, in the panel and on the page
        wait_for(lambda: "helmet: " in _status(wb) and "matched (" in _status(wb), 60, "the helmet's detail line")
        wait_for(lambda: page.get_by_text("matched (").count() > 0, 20, "the helmet line on the page")
        assert "tracked · support" in _status(wb)
        # the Tracker dropdown offers the registry's names; a choice reaches the engine and rebuilds its tracker
        # (paused, so that the status text above the dropdown stops moving it; parameters still apply)
        wb.session.playback.pause()
        for_id = page.locator("label", has_text="Tracker").first.get_attribute("for")
        page.locator(f"[id='{for_id}']").click(timeout=90_000)
        option = page.get_by_role("option", name="aruco")
        wait_for(lambda: option.count() > 0, 20, "the aruco option in the Tracker dropdown")
        assert page.get_by_role("option").count() == len(tracker_names())
        option.first.click(timeout=90_000)
        wait_for(lambda: wb.session.applied.get("tracker.kind") == "aruco", 30, "the engine to apply tracker.kind")
        # serve runs the tracker in a process of its own (server.tracker_process): the new kind goes to it
        wait_for(lambda: wb.session.engine.tracker.config.kind == "aruco", 10, "the ArUco tracker in the engine")
        wb.session.playback.step(1)
        wait_for(lambda: "ArUco: no configured marker found" in _status(wb), 60, "the ArUco detail line")
        wait_for(lambda: page.get_by_text("no pose: no ArUco marker in view").count() > 0, 30, "the no-pose reason")
    finally:
        wb.session.set_param("tracker.kind", "helmet")
        wb.session.playback.play()
        page.close()
