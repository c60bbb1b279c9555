"""The ros2: source against a real DDS camera publisher (a participant of its own, on the loopback interface):
frames with intrinsics from CameraInfo, an unreadable encoding named and passed over while the source waits on,
and silence reported as "no frames from TOPIC for N s"."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from hpt4m.errors import SourceError
from hpt4m.ros2 import msgs as M
from hpt4m.ros2.dds import Participant, to_stamp
from hpt4m.sources import open_source

COLOR, DEPTH, INFO = "/camera/color/image_raw", "/camera/aligned_depth_to_color/image_raw", "/camera/color/camera_info"
W, H = 8, 6


@pytest.fixture(autouse=True)
def loopback_dds(monkeypatch):
    from pathlib import Path

    monkeypatch.setenv("CYCLONEDDS_URI", (Path(__file__).parents[1] / "data" / "cyclonedds-lo.xml").resolve().as_uri())


def images(t: float, color_encoding: str = "rgb8"):
    hdr = M.Header(stamp=to_stamp(t), frame_id="camera_color_optical_frame")
    rgb = np.full((H, W, 3), (10, 20, 30), np.uint8)
    mm = np.full((H, W), 1500, "<u2")  # 1.5 m
    c = M.Image(header=hdr, height=H, width=W, encoding=color_encoding, is_bigendian=0, step=3 * W, data=rgb.tobytes())
    d = M.Image(header=hdr, height=H, width=W, encoding="16UC1", is_bigendian=0, step=2 * W, data=mm.tobytes())
    info = M.CameraInfo(header=hdr, height=H, width=W, distortion_model="plumb_bob", d=[0.0] * 5,
                        k=[5.0, 0, 3.5, 0, 6.0, 2.5, 0, 0, 1], r=[1.0, 0, 0, 0, 1, 0, 0, 0, 1], p=[0.0] * 12)
    return c, d, info


class Camera:
    """Publishes the given image pairs over and over (best-effort readers only get what comes after they match)
    until stopped."""

    def __init__(self, domain: int, pairs: list) -> None:
        self.node = Participant(domain)
        self.w = {t: self.node.writer(t, ty) for t, ty in ((COLOR, M.Image), (DEPTH, M.Image), (INFO, M.CameraInfo))}
        self.pairs, self.stop = pairs, threading.Event()
        self.extra: list = []  # (writer, message) written before the images each round
        self.thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        while not self.stop.is_set():
            for writer, msg in self.extra:
                writer.write(msg)
            for c, d, info in self.pairs:
                self.w[INFO].write(info)
                self.w[DEPTH].write(d)
                self.w[COLOR].write(c)
            self.stop.wait(0.05)

    def __enter__(self) -> "Camera":
        self.thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop.set()
        self.thread.join()
        self.node.close()


def test_frames_with_camera_info_then_silence_is_reported():
    with Camera(91, [images(100.0)]) as cam:
        src = open_source("ros2:91", timeout=5.0)
        cam.stop.set()
        frame = src.read()
    try:
        assert src.kind == "ros2" and src.is_live and src.stamp_origin == pytest.approx(100.0)
        assert (src.intrinsics.fx, src.intrinsics.fy, src.intrinsics.cx, src.intrinsics.cy) == (5.0, 6.0, 3.5, 2.5)
        assert frame.color.shape == (H, W, 3) and tuple(frame.color[0, 0]) == (10, 20, 30)
        assert np.allclose(frame.depth, 1.5) and frame.timestamp == 0.0 and frame.T_world_camera is None
        info = src.info()  # what `hpt4m info ros2:91` prints
        assert info["frames"] == "live" and info["domain"] == 91 and info["note"] == f"intrinsics from {INFO}"
        assert info["topics"] == f"color={COLOR} depth={DEPTH} info={INFO}"
        src.timeout = 0.3
        with pytest.raises(SourceError, match=r"no frames from /camera/color/image_raw .*for 0.3 s"):
            src.read()
    finally:
        src.close()


def test_no_publisher_is_a_clear_error():
    with pytest.raises(SourceError, match=r"no frames from /camera/color/image_raw and "
                                          r"/camera/aligned_depth_to_color/image_raw for 0.5 s \(DDS domain 92\)"):
        open_source("ros2:92", timeout=0.5)


def test_an_unreadable_encoding_is_named_and_the_source_keeps_waiting():
    with Camera(93, [images(1.0, "yuv422")]) as cam:
        src = open_source("ros2:93", timeout=5.0)  # holds the first pair: the unreadable one
        cam.pairs = [images(2.0)]
        try:
            frame = src.read()
        finally:
            src.close()
    assert frame is not None and frame.timestamp == pytest.approx(1.0)  # the good pair, a second after the bad one
    assert len(src.skipped) == 1 and "'yuv422' is not supported" in src.skipped[0][1]
    assert COLOR in src.skipped[0][1] and "waiting" in src.skipped[0][1]


def test_a_bad_domain_is_a_clear_error():
    with pytest.raises(SourceError, match="DDS domain id"):
        open_source("ros2:camera")


def test_a_silent_camera_shows_in_the_session_as_disconnected_and_comes_back():
    from hpt4m_app.session import Session
    from hpt4m_app.settings import load_app_config

    cfg = load_app_config()
    cfg.server.tracker_process = False
    cfg.server.reconnect_interval = 0.1
    with Camera(97, [images(10.0)]) as cam:
        session = Session(cfg, "ros2:97", loop=False, source_options={"timeout": 0.5})
        session.start()
        try:
            cam.stop.set()  # the camera goes silent after its first frame
            _wait(lambda: any("camera disconnected" in e.text for e in session.events.newest_first()))
            assert session.frames_processed >= 1
            why = session.disconnected  # the status line while it is away (each retry says it again)
            assert why is not None and "no frames from /camera/color/image_raw" in why and "for 0.5 s" in why
            cam.pairs = [images(11.0)]
            cam.stop.clear()
            cam.thread = threading.Thread(target=cam._run, daemon=True)
            cam.thread.start()
            _wait(lambda: any("camera back" in e.text for e in session.events.newest_first()))
            _wait(lambda: session.frames_processed >= 2)
            assert session.disconnected is None
        finally:
            session.stop()


def _wait(cond, seconds: float = 20.0) -> None:
    import time

    end = time.monotonic() + seconds
    while not cond():
        assert time.monotonic() < end, "timed out waiting"
        time.sleep(0.02)


def test_the_camera_pose_comes_from_tf():
    from hpt4m.geometry import euler_to_R, invert_T, make_T
    from hpt4m.ros2.dds import transform_stamped
    from hpt4m.sources.tf import T_BODY_OPTICAL

    T_map_link = make_T(euler_to_R(0.3, -0.1, 0.05), np.array([1.0, 2.0, 1.5]))
    cam = Camera(98, [images(50.0)])
    tf = cam.node.writer("/tf", M.TFMessage)
    static = cam.node.writer("/tf_static", M.TFMessage, transient_local=True, depth=1)
    static.write(M.TFMessage(transforms=[transform_stamped(0.0, "camera_link", "camera_color_optical_frame",
                                                           T_BODY_OPTICAL)]))
    cam.extra = [(tf, M.TFMessage(transforms=[transform_stamped(50.0, "map", "camera_link", T_map_link)]))]
    with cam:
        src = open_source("ros2:98", timeout=5.0)
        try:
            frame = src.read()
        finally:
            src.close()
    assert src.world_frame == "map" and src.camera_frame == "camera_color_optical_frame"
    assert np.allclose(frame.T_world_camera, T_map_link @ T_BODY_OPTICAL, atol=1e-9)
    assert np.allclose(invert_T(frame.T_world_camera) @ frame.T_world_camera, np.eye(4), atol=1e-9)
