"""Fixtures for the workbench tests: one real server and one real headless Chromium per module."""

from __future__ import annotations

import contextlib
import time
from pathlib import Path

import numpy as np
import pytest

from hpt4m.config import SCENES_DIR
from hpt4m_app.session import SessionListener
from hpt4m_app.settings import load_app_config

from hpt4m_app.browser import CHROMIUM, CHROMIUM_ARGS  # noqa: F401 (the browser tests import them from here)


def demo_scene() -> str:
    """search-room when it ships, else the first scene there is."""
    if (SCENES_DIR / "search-room.yaml").is_file():
        return "synthetic:search-room"
    return "synthetic:" + sorted(SCENES_DIR.glob("*.yaml"))[0].stem


def make_config(tmp: Path, overrides: dict | None = None, **server):
    """The test workbench's config: output folders under tmp, the true head pose (mapping and display are
    under test here, not tracking; the tracker has its own tests), then `overrides` by section (e.g.
    {"tracker": {"kind": "face"}}) and `server` keys on top."""
    sections = {"thermal": {"pose": "truth"},
                "server": {"output_dir": str(tmp / "out"), "recordings_dir": str(tmp / "rec"),
                           "training_dir": str(tmp / "train")}}
    for name, values in {**(overrides or {}), "server": {**(overrides or {}).get("server", {}), **server}}.items():
        sections[name] = {**sections.get(name, {}), **values}
    return load_app_config(overrides=sections)


class TestOperator(SessionListener):
    """The operator of a test workbench: acknowledges the subject-left alert as soon as it opens, so that its modal
    (which stays until acknowledged, over every page) never blocks a test of something else; a test of the alert
    itself sets `enabled` False."""

    def __init__(self, session) -> None:
        self.session, self.enabled = session, True

    def alert(self, text: str) -> None:
        if self.enabled:
            self.session.acknowledge_alert(who="test operator")


@contextlib.contextmanager
def running_workbench(tmp: Path, *, width: int = 320, height: int = 240, scene: str | None = None,
                      overrides: dict | None = None, first_update_s: float = 30.0, **server):
    """A started Workbench on `scene` (default demo_scene()) with make_config(tmp, overrides, **server), once it
    has sent its first browser update; stopped afterwards."""
    from hpt4m_app.workbench import Workbench
    from hpt4m.sources import open_source

    src = open_source(scene or demo_scene(), width=width, height=height)
    wb = Workbench(make_config(tmp, overrides, **server), src, port=0)
    wb.test_operator = TestOperator(wb.session)
    wb.session.listeners.append(wb.test_operator)  # after the page notices: the modal opens, then it is closed
    wb.start()
    try:
        wait_for(lambda: wb.updates_sent > 0, first_update_s, "the first browser update")
        yield wb
    finally:
        wb.stop()


def wait_for(cond, timeout: float, what, period: float = 0.05):
    """cond()'s first true value within `timeout` s; else an AssertionError naming `what` (a text, or a function
    giving one, read at the time-out)."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        v = cond()
        if v:
            return v
        time.sleep(period)
    raise AssertionError(f"timed out after {timeout}s waiting for {what() if callable(what) else what}")


@pytest.fixture(scope="module")
def workbench(tmp_path_factory):
    # every second pixel (about 14k points): software WebGL on a loaded CPU draws that several times a second
    with running_workbench(tmp_path_factory.mktemp("wb"), decimation=2) as wb:
        yield wb


@pytest.fixture(scope="module")
def browser():
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        yield b
        b.close()


def open_page(browser, wb, *, width: int = 960, height: int = 640):
    page = browser.new_page(viewport={"width": width, "height": height})
    page.goto(wb.url)
    page.wait_for_selector("text=Heat rate", timeout=180_000)  # a loaded machine builds a page slowly
    return page


def dismiss_notifications(page, wait_s: float = 10.0) -> None:
    """Close viser's "Software WebGL rendering detected" toast (it shows a few seconds after connecting, over
    the top left of the view, with an orange stripe that would pass for warm palette colours)."""
    close = page.locator("#webgl-software-rendering button.mantine-Notification-closeButton")
    try:
        close.wait_for(timeout=wait_s * 1000)
        close.click(timeout=2000)
        close.wait_for(state="detached", timeout=5000)
    except Exception:  # a GPU browser shows no toast; one that closed itself meanwhile is gone too
        pass


def slider(page, label: str):
    """The Mantine slider thumb of the GUI slider labelled `label`."""
    for_id = page.locator("label", has_text=label).first.get_attribute("for")
    return page.locator(f"[id='{for_id}'] [role=slider]")


def apply_form(page, form: str = "Thermal parameters") -> None:
    """Click the Apply button of the parameter form `form` (its typed and dragged values apply only then)."""
    page.locator("form", has_text=form).get_by_role("button", name="Apply").click()


def read_only_line(page, label: str):
    """A viewer's line in place of the slider labelled `label` ('Heat rate: 0.5 1/s (read-only)')."""
    return page.locator(".read-only", has_text=f"{label}:")


def tooltips(page) -> int:
    """Mantine tooltips open on the page."""
    return page.locator(".mantine-Tooltip-tooltip").count()


def decode_png(png: bytes) -> np.ndarray:
    """(H, W, 3) uint8 RGB of PNG bytes."""
    import cv2

    return cv2.cvtColor(cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)


def screenshot_array(page) -> np.ndarray:
    return decode_png(page.screenshot())
