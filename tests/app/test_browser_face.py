"""The workbench in a real headless Chromium with the face tracker: the Tracker dropdown offers it, the status
panel shows its state (face / depth-only / lost), and the camera image carries its landmarks."""

from __future__ import annotations

import numpy as np
import pytest

from hpt4m.config import SCENES_DIR

from .conftest import open_page, running_workbench, wait_for

pytestmark = pytest.mark.browser


@pytest.fixture(scope="module")
def face_workbench(tmp_path_factory):
    if not (SCENES_DIR / "face-sweep.yaml").is_file():
        pytest.skip("the face-sweep scene is not in this checkout")
    # the face tracker drives the map (thermal.pose: truth would skip it)
    with running_workbench(tmp_path_factory.mktemp("wbface"), scene="synthetic:face-sweep",
                           overrides={"tracker": {"kind": "face"}, "thermal": {"pose": "tracked"}},
                           first_update_s=60, decimation=2) as wb:
        yield wb


@pytest.mark.slow  # the face tracker in a browser: ~18 s; the default suite keeps to its 10 minutes
def test_face_tracker_runs_in_the_workbench(browser, face_workbench):
    wb = face_workbench
    page = open_page(browser, wb)
    try:
        wait_for(lambda: page.locator("text=Connected").count() > 0, 30, "the page to connect")
        v = wait_for(lambda: (v := wb.latest_view()) is not None and v.track is not None and v.track.detail is not None
                     and v.track.detail.state == "face" and v, 90, "a frame tracked from the face")
        assert v.pose is not None and len(v.track.detail.landmarks_px) == 468
        wait_for(lambda: "face tracker: " in next(iter(wb.pages.values())).status.text.content, 30, "the face tracker's state in the status panel")
        wait_for(lambda: page.get_by_text("face tracker:").count() > 0, 60, "the face tracker's state on the page")
        assert page.locator("label", has_text="Tracker").count() > 0  # the tracker picker in the Engine folder
        # the camera image sent to the browser carries the landmarks in the state's colour. The image is the panel's
        # latest (5 Hz), not the frame above: the subject turns on, and past 60° from the camera the tracker runs no
        # landmark model, so wait for an image of a frame with landmarks
        def landmark_pixels() -> int:
            shown = np.asarray(next(iter(wb.pages.values())).camera.color.image).astype(int)
            near = lambda rgb: int(np.all(np.abs(shown - rgb) < 60, axis=2).sum())  # noqa: E731
            return near((60, 220, 60)) + near((240, 180, 40))  # face (green) or depth-only (amber) landmarks

        wait_for(lambda: landmark_pixels() > 20, 60, "landmarks on the camera image sent to the browser")
    finally:
        page.close()
