"""Capture, train and use, end to end in a real headless Chromium: ROI crops of two classes captured from the
page, a tiny model trained on them by `hpt4m train-ooi --data`, picked in the Model dropdown after a Refresh
(no restart), and its class names in the slice table."""

from __future__ import annotations

import pytest

from app.cli import main

from .conftest import running_workbench, wait_for

pytestmark = pytest.mark.browser


def _field(page, label: str):
    for_id = page.locator("label", has_text=label).first.get_attribute("for", timeout=90_000)
    return page.locator(f"[id='{for_id}']")


def _has_crop(wb) -> bool:
    view = wb.latest_view()
    return view is not None and any(r.crop is not None for r in view.rois)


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
                for n in range(1, 4):
                    wait_for(lambda: _has_crop(wb), 60, "an ROI crop")
                    page.get_by_role("button", name="Capture ROI crop").click(timeout=90_000)
                    wait_for(lambda: len(list((train / cls).glob("*.png"))) >= n, 30, f"crop {n} of {cls}")
            assert sorted(p.name for p in train.iterdir()) == ["alpha", "beta"]

            out = models / "mine.onnx"
            assert main(["train-ooi", "--data", str(train), "--tune-blocks", "0", "--epochs", "5", "--input-size", "96",
                         "--out", str(out), "--debug-dir", ""]) == 0

            wb.playback.pause()  # the panels above the dropdown stop moving it
            page.get_by_role("button", name="Refresh models").click(timeout=90_000)
            _field(page, "Model").click(timeout=90_000)
            option = page.get_by_role("option", name=str(out.resolve()))
            wait_for(lambda: option.count() > 0, 30, "the new model in the Model dropdown")
            option.first.click(timeout=90_000)
            wait_for(lambda: wb.applied.get("ooi.model") == str(out.resolve()), 30, "the engine to take the model")
            assert wb.engine.ooi.classifier.classes[:2] == ["alpha", "beta"]
            wb.playback.play()
            wait_for(lambda: "alpha " in wb.camera_panel.scores.content, 120, "the new labels in the slice table")
            wait_for(lambda: page.get_by_text("alpha 0.").count() + page.get_by_text("beta 0.").count() > 0, 60,
                     "the labels on the page")
            page.screenshot(path=str(tmp_path / "model.png"))
        finally:
            page.close()
