"""Models in the workbench, in a real headless Chromium. Quick: a model put in the models folder while the page is
open is offered after a Refresh (no restart) and classifies at once. Slow, end to end: ROI crops of two classes
captured from the page, a tiny model trained on them by `hpt4m train-ooi --data`, picked the same way; the OOI
stage classifies with its classes at once, and the page's slice table shows them."""

from __future__ import annotations

import re
import shutil

import pytest

from hpt4m_app.cli import main
from hpt4m.config import STATIC_DIR

from .conftest import open_page, running_workbench, wait_for

pytestmark = pytest.mark.browser


def _field(page, label: str):
    for_id = page.locator("label", has_text=label).first.get_attribute("for", timeout=90_000)
    return page.locator(f"[id='{for_id}']")


def _has_crop(wb) -> bool:
    view = wb.latest_view()
    return view is not None and any(r.crop is not None for r in view.rois)


def _capture(page, wb, folder, n: int) -> None:
    """Press Capture ROI crop until the folder holds n crops (a press while the frame has no ROI saves none)."""
    for _ in range(5):
        wait_for(lambda: _has_crop(wb), 60, "an ROI crop")
        page.get_by_role("button", name="Capture ROI crop").click(timeout=90_000)
        try:
            wait_for(lambda: len(list(folder.glob("*.png"))) >= n, 20, f"crop {n} in {folder.name}")
            return
        except AssertionError:
            continue
    raise AssertionError(f"no crop {n} in {folder} after five presses; events: {wb.session.events.as_html(system=True)[-400:]}")


def _choose_model(page, wb, path) -> None:
    """Refresh the Model dropdown and pick `path` in it (paused, so the panels above stop moving it)."""
    wb.session.playback.pause()
    page.get_by_role("button", name="Refresh models").click(timeout=90_000)
    _field(page, "Model").click(timeout=90_000)
    option = page.get_by_role("option", name=str(path.resolve()))
    wait_for(lambda: option.count() > 0, 30, "the new model in the Model dropdown")
    option.first.click(timeout=90_000)
    wait_for(lambda: wb.session.applied.get("ooi.model") == str(path.resolve()), 30, "the engine to take the model")


def test_a_model_put_in_the_models_folder_is_offered_after_refresh(browser, tmp_path):
    models = tmp_path / "models"
    with running_workbench(tmp_path, decimation=4, models_dir=str(models)) as wb:
        page = open_page(browser, wb)
        try:
            assert len(wb.session.model_choices()) == 1  # the shipped model alone
            models.mkdir()
            copy = models / "copy.onnx"
            for suffix in (".onnx", ".yaml"):  # the model and its card
                shutil.copy(STATIC_DIR / "models" / f"ooi{suffix}", copy.with_suffix(suffix))
            _choose_model(page, wb, copy)
            assert wb.session.applied.get("ooi.classifier") == "onnx"
            assert type(wb.session.engine.ooi.classifier).__name__ == "OnnxClassifier"
            wb.session.playback.play()
            page.get_by_text("classifier onnx (copy.onnx)").first.wait_for(timeout=60_000)  # the slice table
        finally:
            page.close()


@pytest.mark.slow
@pytest.mark.timeout(1200)  # a page, four captures and a training run: minutes on a loaded 2-core machine
def test_capture_train_and_choose_the_new_model(browser, tmp_path):
    models = tmp_path / "models"
    with running_workbench(tmp_path, decimation=4, models_dir=str(models)) as wb:
        page = browser.new_page(viewport={"width": 960, "height": 640})
        page.goto(wb.url)
        page.wait_for_selector("text=Heat rate", timeout=240_000)  # a loaded machine draws slowly
        try:
            wait_for(lambda: _has_crop(wb), 180, "an ROI crop")
            train = tmp_path / "train"
            previous = "red_ball"  # the Class name box's initial text
            for cls in ("alpha", "beta"):
                box = page.locator(f"input[value='{previous}']").first.element_handle(timeout=120_000)  # Class name
                box.fill(cls)
                box.press("Enter")
                previous = cls
                for n in range(1, 3):
                    _capture(page, wb, train / cls, n)
            assert sorted(p.name for p in train.iterdir()) == ["alpha", "beta"]

            out = models / "mine.onnx"
            assert main(["train-ooi", "--data", str(train), "--tune-blocks", "0", "--epochs", "5", "--input-size", "96",
                         "--out", str(out), "--debug-dir", ""]) == 0

            _choose_model(page, wb, out)
            assert wb.session.engine.ooi.classifier.classes[:2] == ["alpha", "beta"]
            # from the start: the subject's first dwell comes within seconds (where the training left the source,
            # the subject may be walking out, with no search until the loop, minutes away on a loaded machine)
            wb.session.seek(0)
            wb.session.playback.play()
            page.get_by_text("classifier: mine.onnx").first.wait_for(timeout=120_000)  # the events log
            # the slice table on the page names the model, and its rows score the new model's classes
            page.get_by_text("classifier onnx (mine.onnx)").first.wait_for(timeout=60_000)

            def new_scores() -> bool:
                latest = wb.session.engine.ooi.searcher.latest()
                return latest is not None and any({"alpha", "beta"} & set(s) for s in latest.table().values())
            wait_for(new_scores, 180, "a slice search scored by the new model", period=0.5)
            row = page.get_by_role("cell", name=re.compile(r"\b(alpha|beta) \d\.\d\d"))
            wait_for(lambda: row.count() > 0, 60, "the new model's labels in the slice table")
            page.screenshot(path=str(tmp_path / "model.png"))
        finally:
            page.close()
