"""The workbench in a real headless Chromium: it connects and draws, sliders reach the engine (on Apply) and every client,
playback controls the frame, the ROI panel and OOI labels show, snapshots write files that load back."""

from __future__ import annotations

import time

import numpy as np
import pytest

from hpt4m_app.panels.engine import SLIDERS, slider_label
from hpt4m_app.state.coloring import heat_palette

from .conftest import apply_form, decode_png, dismiss_notifications, open_page, read_only_line, slider, wait_for

pytestmark = pytest.mark.browser


@pytest.fixture(scope="module")
def page(browser, workbench):
    p = open_page(browser, workbench)
    yield p
    p.close()


@pytest.fixture(scope="module")
def second(browser, workbench):
    """A second client, connected while the first one changes things."""
    p = open_page(browser, workbench, width=800, height=480)
    yield p
    p.close()


def _palette_pixels(img: np.ndarray, heat_lo: float, heat_hi: float, tol: int = 16) -> int:
    """Pixels within `tol` levels of the heat palette between two heat values."""
    pal = heat_palette(np.linspace(heat_lo, heat_hi, 32)).astype(np.int16)
    px = img.reshape(-1, 1, 3).astype(np.int16)
    return int((np.abs(px - pal[None]).max(axis=2).min(axis=1) <= tol).sum())


def _canvas(page) -> np.ndarray:
    """A screenshot of the 3D view only (the control panel on the right cut off)."""
    vp = page.viewport_size
    png = page.screenshot(clip={"x": 0, "y": 0, "width": vp["width"] - 420, "height": vp["height"]})
    return decode_png(png)


BOTTLE_1_DWELL = 140  # search-room frame (30 fps) in the subject's 3 s look at bottle_1
HIDDEN = ("heat", "slice", "helmet", "gaze", "ooi", "rois", "frontiers", "frustum")  # drawn in warm colours of their own


def test_page_connects_and_draws_the_cloud(page, workbench):
    wait_for(lambda: page.locator("text=Connected").count() > 0, 30, "the page to connect")
    dismiss_notifications(page)
    assert page.locator("text=Share").count() == 0  # the share-link button is hidden
    saved = {p: workbench.session.live.get(p) for p in ("thermal.heat_rate", "server.point_size")}
    for layer in HIDDEN:
        workbench.set_layer(layer, False)
    try:
        # the camera colours first: the room alone shows (almost) no warm palette colours
        workbench.session.set_param("server.color_mode", "rgb")
        workbench.session.set_param("server.point_size", 0.03)
        sent = workbench.updates_sent
        wait_for(lambda: workbench.updates_sent > sent + 10 and workbench.scene.points_shown > 10_000, 30,
                 "the cloud in camera colours")
        cold = _palette_pixels(_canvas(page), 0.65, 1.0)
        # then the subject's look at bottle_1 at the highest heat rate: yellows and reds must appear on screen
        workbench.session.set_param("thermal.heat_rate", 10.0)
        workbench.session.set_param("server.color_mode", "thermal")
        workbench.session.playback.seek(BOTTLE_1_DWELL)
        wait_for(lambda: (v := workbench.latest_view()) is not None and (v.pixel_heat >= 0.65).sum() > 100, 60,
                 "warm pixels in the engine's map")
        warm = wait_for(lambda: (n := _palette_pixels(_canvas(page), 0.65, 1.0)) > cold + 300 and n, 60,
                        "yellow and red points on screen")
        assert warm > cold + 300, (warm, cold)
    finally:
        for p, value in saved.items():
            workbench.session.set_param(p, value)
        for layer in HIDDEN:
            workbench.set_layer(layer, True)


def test_roi_panel_and_ooi_labels(page, workbench):
    wait_for(lambda: (v := workbench.latest_view()) is not None and v.rois, 90, "an ROI on search-room")
    wait_for(lambda: page.locator("text=ROI crop").count() > 0, 20, "the ROI crop panel")
    wait_for(lambda: (v := workbench.latest_view()) is not None and v.instances, 120, "an OOI instance")
    inst = workbench.latest_view().instances[0]
    # labels are drawn in WebGL, not the DOM: the scene's label node is checked, and the panels' text in the page
    label = workbench.scene.inst_labels[0]
    wait_for(lambda: label.visible and label.text.startswith(f"{inst.cls} #{inst.number} · "), 10, "the OOI label node")
    box = workbench.scene.inst_boxes[0]
    assert np.allclose(box.position, workbench.latest_view().instances[0].center_world, atol=0.05)
    wait_for(lambda: page.get_by_text(f"object type: {inst.cls}").count() > 0, 20, "the type event in the log")
    wait_for(lambda: page.get_by_text(f"OOI {inst.cls}").count() > 0, 20, "the OOI type in the status panel")


def test_gaze_cylinder_follows_the_envelope_the_engine_used(page, workbench):
    saved = {p: workbench.session.live.get(p) for p in ("thermal.max_range", "thermal.envelope_diameter")}
    gaze = workbench.scene.gaze
    try:
        workbench.session.set_param("thermal.max_range", 2.5)
        workbench.session.set_param("thermal.envelope_diameter", 0.8)
        wait_for(lambda: gaze.visible and abs(gaze.radius - 0.4) < 1e-9, 30,
                 "the gaze cylinder to take the new envelope (0.8 m wide)")
        v = workbench.latest_view()
        assert (v.envelope_range, v.envelope_diameter) == (2.5, 0.8)
        assert 0.0 < v.gaze_length <= 2.5  # it ends at the first surface, or at the envelope's end
    finally:
        for p, value in saved.items():
            workbench.session.set_param(p, value)


@pytest.fixture
def paused(workbench):
    """Playback paused: no new frames, so the browsers are not kept busy drawing (parameters still apply)."""
    workbench.session.playback.pause()
    yield
    workbench.session.playback.play()


@pytest.mark.parametrize("path", list(SLIDERS))
def test_slider_reaches_engine_and_second_client(page, second, workbench, paused, path):
    before = workbench.session.live.get(path)
    thumb = slider(page, slider_label(path))
    thumb.focus()
    for _ in range(3):
        thumb.press("ArrowRight")
    expected = before + 3 * SLIDERS[path][1]
    page.wait_for_timeout(1000)
    assert workbench.session.live.get(path) == before  # a dragged value is pending too, until Apply
    apply_form(page)
    wait_for(lambda: abs(workbench.session.live.get(path) - expected) < 1e-6, 10, f"{path} to become {expected}")
    wait_for(lambda: abs(workbench.session.applied.get(path, -1) - expected) < 1e-6, 10, f"the engine to apply {path}")
    assert abs(workbench.session.engine.get_param(path) - expected) < 1e-6
    other = read_only_line(second, SLIDERS[path][0])  # the second client only watches: a line, not a slider
    wait_for(lambda: f"{SLIDERS[path][0]}: {expected:g} " in other.inner_text(), 10,
             f"the second client's {path} line to show {expected:g}")


def _frame_index(wb) -> int:
    return wb.session.latest.frame.index


@pytest.mark.slow  # 100 s under load; the seek replay has a quick test in test_browser_ui.py
def test_play_pause_step_and_seek(page, workbench):
    page.get_by_role("button", name="Pause").click()
    wait_for(lambda: not workbench.session.playback.playing, 5, "pause")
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
    for _ in range(5):  # a seek now replays the map up to its frame, so step a few frames on rather than to the end
        thumb.press("ArrowRight")
    wait_for(lambda: _frame_index(workbench) == 5, 60, "seek to frame 5 (replayed from frame 0)")
    page.get_by_role("button", name="Play").click()
    wait_for(lambda: workbench.session.playback.playing, 5, "play")


def test_save_snapshot_files_load_back(page, workbench, paused):
    import cv2
    import open3d as o3d

    from hpt4m_app.settings import load_app_config as load_config

    page.get_by_role("button", name="Save snapshot").click()
    wait_for(lambda: page.locator("text=snapshot saved").count() > 0, 30, "the snapshot path to show")
    out_root = workbench.session.live.get("server.output_dir")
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
    assert cfg.thermal.heat_rate == workbench.session.live.get("thermal.heat_rate")
