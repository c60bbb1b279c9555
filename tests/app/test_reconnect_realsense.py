"""A RealSense camera unplugged during `serve` and plugged back: the SDK's software device closed (gone from the
device list) and made again with the same serial. The workbench reports it, keeps its engine, and resumes."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

pytest.importorskip("pyrealsense2")

from hpt4m_app.workbench import Workbench  # noqa: E402
from hpt4m.sources import open_source  # noqa: E402
from hpt4m.sources.realsense import SoftwareCamera  # noqa: E402
from hpt4m.types import Intrinsics  # noqa: E402

from .conftest import make_config, wait_for  # noqa: E402

K = Intrinsics(64, 48, 55.0, 56.0, 31.3, 23.8)
SERIAL = "SW-RECONNECT"


def stream(cam: SoftwareCamera, stop: threading.Event) -> threading.Thread:
    """Push frames at 30 fps until `stop`, as a plugged-in camera delivers them."""
    def run():
        assert cam.wait_until_opened(30.0)
        depth = np.full((K.height, K.width), 1.5, np.float32)
        i = 0
        while not stop.is_set():
            cam.push(np.full((K.height, K.width, 3), i % 256, np.uint8), depth, i / 30)
            i += 1
            time.sleep(1 / 30)

    th = threading.Thread(target=run, daemon=True)
    th.start()
    return th


def test_unplugged_realsense_reconnects(tmp_path):
    cam, stop = SoftwareCamera(K, serial=SERIAL), threading.Event()
    src = open_source(f"realsense:{SERIAL}", timeout=1.0)
    th = stream(cam, stop)
    wb = Workbench(make_config(tmp_path, reconnect_interval=0.3), src, port=0).start()
    try:
        wait_for(lambda: wb.session.frames_processed > 10, 60, "frames from the software camera")
        engine, before = wb.session.engine, wb.session.frames_processed
        stop.set()
        th.join()
        cam.close()  # unplugged: the device leaves the SDK's list
        wait_for(lambda: "no frame in 1 s" in (wb.session.disconnected or ""), 30, "the disconnect")
        wait_for(lambda: "no RealSense device" in (wb.session.disconnected or ""), 30, "a failed reopen")
        # reported, and nothing the engine did is undone (frames still queued at the stop may or may not arrive)
        assert "camera disconnected" in wb.session.events.as_markdown() and wb.session.frames_processed >= before
        cam, stop = SoftwareCamera(K, serial=SERIAL), threading.Event()  # plugged back
        th = stream(cam, stop)
        wait_for(lambda: wb.session.disconnected is None, 60, "the reconnect")
        n = wb.session.frames_processed
        wait_for(lambda: wb.session.frames_processed > n + 10, 60, "frames after the reconnect")
        assert wb.session.engine is engine and wb.session.source is not src and wb.session.source.kind == "realsense"
        assert any(e.text.startswith("camera back after ") for e in wb.session.events.newest_first())
    finally:
        wb.stop()
        stop.set()
        th.join()
        cam.close()
