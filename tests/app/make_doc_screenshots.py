"""Make the workbench's and the report's pictures in docs/ from real runs, in headless Chromium at 1366x768:

- docs/operator-alert.png: the operator's view on search-room when the subject-left alert has opened;
- docs/researcher-panel.png: the researcher's panel on clustered, the Engine folder open, a typed value pending;
- docs/trial-report.png: the trial report of a `hpt4m process synthetic:search-room --report` run folder.

    .venv/bin/python -m tests.app.make_doc_screenshots [--run RUN_DIR] [--only alert|panel|report ...]

Slow (the alert comes at the end of search-room's run: minutes here); not a test."""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from tests.app.conftest import (CHROMIUM, CHROMIUM_ARGS, dismiss_notifications, open_page, running_workbench,
                                wait_for)
from tests.helpers import REPO

DOCS = REPO / "docs"
PAGE = {"width": 1366, "height": 768}
ALERT_TITLE = "Subject left: objects undiscovered"


def hide_webgl_toast(page) -> None:
    """viser's 'Software WebGL rendering detected' toast, which this machine's headless Chromium gets (a GPU
    browser does not), comes late on a slow page and outlives its close button's click: keep it off the picture."""
    page.add_style_tag(content="#webgl-software-rendering { display: none !important; }")
    page.wait_for_timeout(1000)


def operator_alert(browser, out: Path) -> None:
    """search-room played from its start (a seek's replay raises no alert) until the subject leaves."""
    # the tracked pose: the simulator's true pose goes on when the subject has left the view, so with
    # thermal.pose: truth the subject is never lost and no alert comes
    # (640x480: at the test's 320x240 the helmet tracker loses the subject for 3 s near frame 300, a false alert)
    with running_workbench(Path(tempfile.mkdtemp()), scene="synthetic:search-room", width=640, height=480,
                           overrides={"thermal": {"pose": "tracked"}}) as wb:
        wb.test_operator.enabled = False  # the alert stays open for the picture
        session = wb.session
        session.playback.loop = False
        session.playback.set_speed(4.0)  # as fast as the engine goes
        page = open_page(browser, wb, **PAGE)
        page.set_default_timeout(180_000)
        dismiss_notifications(page)
        wait_for(lambda: session.alert is not None, 1500, "the subject-left alert")
        session.playback.pause()
        wait_for(lambda: page.get_by_text(ALERT_TITLE).count() > 0, 120, "the alert modal")
        page.wait_for_timeout(5000)  # the pulsing boxes drawn
        hide_webgl_toast(page)
        page.screenshot(path=str(out), timeout=180_000)
        page.close()


def researcher_panel(browser, out: Path) -> None:
    from hpt4m_app.panels.engine import slider_label
    from tests.app.test_browser_ui import _input_by_label

    with running_workbench(Path(tempfile.mkdtemp()), scene="synthetic:clustered", width=640, height=480) as wb:
        session = wb.session
        wait_for(lambda: session.latest is not None and session.latest.frame.index >= 240, 900, "a warm map")
        session.playback.pause()
        page = open_page(browser, wb, **PAGE)
        page.set_default_timeout(180_000)
        dismiss_notifications(page)
        page.get_by_text("Role", exact=True).click()  # folded: the Engine folder comes up beside the view
        box = _input_by_label(page, slider_label("thermal.heat_rate"))
        box.select_text()
        box.press_sequentially("0.5", delay=150)
        wait_for(lambda: page.get_by_text("typed, not applied:").count() > 0, 60, "the pending line")
        page.get_by_text("Thermal parameters").first.scroll_into_view_if_needed()
        page.mouse.move(400, 400)
        page.wait_for_timeout(4000)
        hide_webgl_toast(page)
        page.screenshot(path=str(out), timeout=180_000)
        page.close()


def trial_report(browser, run_dir: Path, out: Path) -> None:
    page = browser.new_page(viewport={"width": 1200, "height": 900})
    page.goto((run_dir / "report.html").resolve().as_uri())
    page.wait_for_timeout(2000)
    page.screenshot(path=str(out), full_page=True, timeout=180_000)
    page.close()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run", type=Path, help="a `hpt4m process synthetic:search-room --report` folder (for the report)")
    ap.add_argument("--only", nargs="*", choices=("alert", "panel", "report"), default=("alert", "panel", "report"))
    args = ap.parse_args()
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        if "report" in args.only:
            if args.run is None:
                raise SystemExit("--run RUN_DIR: the process run whose report.html to picture")
            trial_report(browser, args.run, DOCS / "trial-report.png")
        if "panel" in args.only:
            researcher_panel(browser, DOCS / "researcher-panel.png")
        if "alert" in args.only:
            operator_alert(browser, DOCS / "operator-alert.png")
        browser.close()


if __name__ == "__main__":
    main()
