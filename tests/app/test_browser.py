"""The workbench in a real headless Chromium: it connects and draws, sliders reach the engine and every client,
playback controls the frame, the ROI panel and OOI labels show, snapshots write files that load back."""

from __future__ import annotations

import time

import numpy as np
import pytest

from app.panels.engine import SLIDERS, slider_label
from hpt4m.display import heat_palette

from .conftest import open_page, screenshot_array, slider, wait_for

pytestmark = pytest.mark.browser


@pytest.fixture(scope="module")
def page(browser, workbench):
    p = open_page(browser, workbench)
    yield p
    p.close()


def _palette_pixels(img: np.ndarray, heat_lo: float, heat_hi: float) -> int:
    """Pixels within a few levels of the heat palette between two heat values."""
    pal = heat_palette(np.linspace(heat_lo, heat_hi, 24)).astype(np.int16)
    px = img[::2, ::2].reshape(-1, 1, 3).astype(np.int16)
    return int((np.abs(px - pal[None]).max(axis=2).min(axis=1) <= 12).sum())


def test_page_connects_and_draws_the_cloud(page, workbench):
    wait_for(lambda: page.locator("text=Connected").count() > 0, 30, "the page to connect")
    # heat-only colouring paints every point with the palette: the cloud must be on screen in those colours
    workbench.set_param("server.color_mode", "heat")
    wait_for(lambda: _palette_pixels(screenshot_array(page), 0.0, 1.0) > 2000, 30, "palette-coloured points")
    if workbench.engine is not None:  # with the engine, the gaze heats the scene: warm palette colours appear
        rate = workbench.live.get("thermal.heat_rate")
        workbench.set_param("thermal.pose", "truth")  # mapping, not tracking, is under test here
        workbench.set_param("thermal.heat_rate", 3.0)
        wait_for(lambda: (v := workbench.latest_view()) is not None and v.pixel_heat is not None
                 and (v.pixel_heat >= 0.1).sum() > 20, 90, "warm pixels in the engine's map")
        # what the browser is sent: the cloud's colours carry the warm palette (software WebGL's rendering of a
        # few warm points at this size is not reliable enough to count on screen)
        warm = heat_palette(np.linspace(0.1, 1.0, 48)).astype(np.int16)
        sent = lambda: np.asarray(workbench.scene.cloud.colors, np.int16)
        wait_for(lambda: (np.abs(sent()[:, None] - warm[None]).max(axis=2).min(axis=1) <= 4).sum() > 20, 30,
                 "warm palette colours in the cloud sent to the browser")
        workbench.set_param("thermal.heat_rate", rate)
        workbench.set_param("thermal.pose", "tracked")
    workbench.set_param("server.color_mode", "thermal")
    assert page.locator("text=Share").count() == 0  # the share-link button is hidden


def test_roi_panel_and_ooi_labels(page, workbench):
    if workbench.engine is None:
        pytest.skip("hpt4m.engine has not landed: no ROIs or OOIs to show")
    wait_for(lambda: (v := workbench.latest_view()) is not None and v.rois, 90, "an ROI on search-room")
    wait_for(lambda: page.locator("text=ROI crop").count() > 0, 20, "the ROI crop panel")
    wait_for(lambda: (v := workbench.latest_view()) is not None and v.instances, 120, "an OOI instance")
    cls = workbench.latest_view().instances[0].cls
    wait_for(lambda: page.get_by_text(cls).count() > 0, 20, f"an OOI label naming {cls}")


@pytest.mark.parametrize("path", list(SLIDERS))
def test_slider_reaches_engine_and_second_client(page, browser, workbench, path):
    before = workbench.live.get(path)
    thumb = slider(page, slider_label(path))
    thumb.focus()
    for _ in range(3):
        thumb.press("ArrowRight")
    expected = before + 3 * SLIDERS[path][1]
    wait_for(lambda: abs(workbench.live.get(path) - expected) < 1e-6, 10, f"{path} to become {expected}")
    wait_for(lambda: abs(workbench.applied.get(path, -1) - expected) < 1e-6, 10, f"the engine to apply {path}")
    if workbench.engine is not None and hasattr(workbench.engine, "get_param"):
        assert abs(workbench.engine.get_param(path) - expected) < 1e-6
    second = open_page(browser, workbench)
    try:
        now = float(slider(second, slider_label(path)).get_attribute("aria-valuenow"))
        assert abs(now - expected) < 1e-6
    finally:
        second.close()


def _frame_index(wb) -> int:
    return wb._latest[1].index


def test_play_pause_step_and_seek(page, workbench):
    page.get_by_role("button", name="Pause").click()
    wait_for(lambda: not workbench.playback.playing, 5, "pause")
    time.sleep(0.3)
    paused_at = _frame_index(workbench)
    time.sleep(0.6)
    assert _frame_index(workbench) == paused_at
    page.get_by_role("button", name="Step").click()
    wait_for(lambda: _frame_index(workbench) == paused_at + 1, 5, "one step")
    thumb = slider(page, "Frame")
    thumb.focus()
    thumb.press("Home")
    wait_for(lambda: _frame_index(workbench) == 0, 10, "seek to frame 0")
    thumb.press("End")
    wait_for(lambda: _frame_index(workbench) == workbench.playback.frame_count - 1, 10, "seek to the last frame")
    page.get_by_role("button", name="Play").click()
    wait_for(lambda: workbench.playback.playing, 5, "play")


def test_save_snapshot_files_load_back(page, workbench):
    import cv2
    import open3d as o3d

    from hpt4m.config import load_config

    page.get_by_role("button", name="Save snapshot").click()
    wait_for(lambda: page.locator("text=snapshot saved").count() > 0, 30, "the snapshot path to show")
    out_root = workbench.live.get("server.output_dir")
    from pathlib import Path

    snaps = sorted(Path(out_root).glob("snapshot-*"))
    assert snaps, f"no snapshot under {out_root}"
    snap = snaps[-1]
    assert snap.name in page.locator("text=snapshot saved").first.inner_text()
    cloud = o3d.io.read_point_cloud(str(snap / "cloud.ply"))
    assert len(cloud.points) > 1000 and cloud.has_colors()
    assert cv2.imread(str(snap / "color.png")) is not None
    assert cv2.imread(str(snap / "view.png")).shape[:2] == (720, 1280)
    cfg = load_config(snap / "params.yaml")
    assert cfg.thermal.heat_rate == workbench.live.get("thermal.heat_rate")
