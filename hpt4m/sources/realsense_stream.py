"""What live and recorded RealSense sources share: loading pyrealsense2, picking and opening the streams into one
`rs.syncer`, pairing framesets and aligning depth to colour into a Frame (`RealSenseBase`).

pyrealsense2 is optional (the `[realsense]` extra) and imported only by `load_sdk()`, when a source is opened.
"""

from __future__ import annotations

import logging
from typing import Any, Optional

import numpy as np
from numpy.typing import NDArray

from ..errors import DependencyError, SourceError
from ..types import Frame, Intrinsics
from .base import FrameSource

log = logging.getLogger("hpt4m.sources.realsense")  # the name it logged under before the split
INSTALL_HINT = "pip install pyrealsense2==2.59.1.11053 (or pip install -e '.[realsense]')"
MAX_UNPAIRED = 30  # framesets without both streams passed over before a live source gives up
POLL_MS = 50  # how often a playback's end is checked while waiting for a frame
SYNC_QUEUE = 10  # framesets the syncer holds for a slow reader (a third of a second at 30 fps) before it drops


def load_sdk():
    try:
        import pyrealsense2 as rs
    except ImportError:
        raise DependencyError(f"the Python package `pyrealsense2` (Intel RealSense SDK) is missing; {INSTALL_HINT}") from None
    return rs


def _intrinsics(profile) -> Intrinsics:
    i = profile.as_video_stream_profile().get_intrinsics()
    return Intrinsics(int(i.width), int(i.height), float(i.fx), float(i.fy), float(i.ppx), float(i.ppy))


def _stream_text(profile) -> str:
    v = profile.as_video_stream_profile()
    return f"{profile.stream_name().lower()} {str(profile.format()).split('.')[-1]} {v.width()}x{v.height()}@{profile.fps()}"


def _color_array(frame, rs) -> NDArray[np.uint8]:
    """(H, W, 3) uint8 RGB from an rgb8 / bgr8 / rgba8 / bgra8 colour frame."""
    a = np.asanyarray(frame.get_data())
    fmt = frame.get_profile().format()
    if fmt in (rs.format.rgb8, rs.format.rgba8):  # copies: the SDK reuses the frame's memory once released
        return np.array(a[:, :, :3], order="C")
    if fmt in (rs.format.bgr8, rs.format.bgra8):
        return np.array(a[:, :, 2::-1], order="C")
    raise FrameError(f"colour format {fmt} is not supported; stream rgb8, bgr8, rgba8 or bgra8")


def _profile_rank(p, width: Optional[int], height: Optional[int], fps: Optional[int]) -> tuple:
    """Sort key: profiles of the wanted size and rate (default 640x480@30) first, the sensor's default next."""
    v = p.as_video_stream_profile()
    return (v.width() != (width or 640), v.height() != (height or 480), p.fps() != (fps or 30), not p.is_default())


def same_geometry(depth_profile, color_profile) -> bool:
    """Depth already lies in the colour camera (equal intrinsics, identity extrinsics): aligning would only
    add the SDK's resampling holes."""
    d, c = depth_profile.as_video_stream_profile(), color_profile.as_video_stream_profile()
    try:
        ex = d.get_extrinsics_to(c)
    except RuntimeError:  # no extrinsics recorded between them
        return False
    di, ci = d.get_intrinsics(), c.get_intrinsics()
    same_k = all(abs(getattr(di, k) - getattr(ci, k)) < 1e-6 for k in ("fx", "fy", "ppx", "ppy")) and \
        (di.width, di.height) == (ci.width, ci.height)
    return same_k and np.allclose(ex.rotation, np.eye(3).ravel(), atol=1e-9) and np.allclose(ex.translation, 0, atol=1e-9)


def device_info(dev, rs) -> dict:
    """Name, serial and firmware of an SDK device (fields it does not report are left out)."""
    out = {}
    for key, field in (("name", rs.camera_info.name), ("serial", rs.camera_info.serial_number),
                       ("firmware", rs.camera_info.firmware_version), ("product_line", rs.camera_info.product_line)):
        if dev.supports(field):
            out[key] = dev.get_info(field)
    return out


class RealSenseBase(FrameSource):
    """What live and recorded RealSense sources share: aligning a frameset to colour and making a Frame."""

    registered = True

    def _init_common(self, uri: str) -> None:
        self._rs = load_sdk()
        self.uri = uri
        self._align = self._rs.align(self._rs.stream.color)
        self._needs_align = True  # False when depth already lies in the colour camera (same_geometry)
        self._reset_pairing()
        self._index = 0
        self.device: dict = {}
        self.streams: list[str] = []
        self.depth_scale = 0.001

    def _reset_pairing(self) -> None:
        self._last_numbers = (-1, -1)  # (depth, colour) frame numbers of the last pair handed out
        self._single: dict[str, Any] = {}  # a lone depth or colour frame waiting for its partner

    def _pair(self, frames) -> Optional[tuple[Any, Any, Any]]:
        """(frameset or None, depth frame, colour frame) for a new depth + colour pair, else None.

        The SDK sends a frameset for each new frame of *either* stream (the other one repeated): a pair is new
        when both frame numbers are. Its syncer also sends the first frames one by one while it learns the
        streams: a lone depth and a lone colour frame with the same timestamp make a pair too (no frameset)."""
        d, c = frames.get_depth_frame(), frames.get_color_frame()
        whole = frames
        if not d or not c:
            lone = d or c
            if not lone:
                return None
            self._single["depth" if d else "color"] = lone
            d, c = self._single.get("depth"), self._single.get("color")
            if d is None or c is None or abs(d.get_timestamp() - c.get_timestamp()) > 500.0 / max(self.fps, 1.0):
                return None
            whole = None
        self._single = {}
        numbers = (int(d.get_frame_number()), int(c.get_frame_number()))
        if numbers[0] == self._last_numbers[0] or numbers[1] == self._last_numbers[1]:
            return None
        self._last_numbers = numbers
        return whole, d, c

    def _frame(self, pair: tuple[Any, Any, Any]) -> Optional[Frame]:
        """A Frame from a pair of _pair(); None for a lone pair whose depth would need aligning (the SDK aligns
        framesets only)."""
        frames, d, c = pair
        if self._needs_align:
            if frames is None:
                log.info("%s: passing over a first frame that came unpaired and needs aligning", self.uri)
                return None
            frames = self._align.process(frames)
            d, c = frames.get_depth_frame(), frames.get_color_frame()
        depth = np.asanyarray(d.get_data()).astype(np.float32) * np.float32(d.get_units())
        f = Frame(color=_color_array(c, self._rs), depth=depth, intrinsics=self.intrinsics,
                  timestamp=float(c.get_timestamp()) * 1e-3, index=self._index, registered=True)
        self._index += 1
        return f

    def _open_streams(self, dev, width: Optional[int] = None, height: Optional[int] = None,
                      fps: Optional[int] = None, *, playback=None) -> None:
        """Open the depth and colour sensors of `dev` into one syncer and start them. A playback is paused
        meanwhile, so that no recorded frame goes by before both sensors listen."""
        rs = self._rs
        self._sensors: list = []
        self.device = device_info(dev, rs)
        (depth_sensor, depth_p), (color_sensor, color_p) = self._profiles(dev, width, height, fps)
        self.streams = [_stream_text(depth_p), _stream_text(color_p)]
        self.intrinsics, self.fps = _intrinsics(color_p), float(color_p.fps())
        self._needs_align = not same_geometry(depth_p, color_p)
        if depth_sensor.supports(rs.option.depth_units):
            self.depth_scale = float(depth_sensor.get_option(rs.option.depth_units))
        self._sync = rs.syncer(SYNC_QUEUE)
        self._reset_pairing()
        if playback is not None:
            playback.pause()
        try:
            for sensor, prof in ((depth_sensor, depth_p), (color_sensor, color_p)):
                sensor.open(prof)
                self._sensors.append(sensor)
            for sensor in self._sensors:
                sensor.start(self._sync)
        except RuntimeError as e:
            self._close_streams()
            raise SourceError(f"{self.uri}: cannot start the RealSense streams ({e})") from None
        if playback is not None:
            playback.resume()

    def _profiles(self, dev, width: Optional[int], height: Optional[int], fps: Optional[int]):
        """(sensor, profile) for depth z16 and for colour: the requested size/rate, else 640x480@30, else the
        sensor's default."""
        rs = self._rs
        picked = {}
        for sensor in dev.query_sensors():
            for kind, fmts in ((rs.stream.depth, (rs.format.z16,)),
                               (rs.stream.color, (rs.format.rgb8, rs.format.bgr8, rs.format.rgba8, rs.format.bgra8))):
                cands = [p for p in sensor.get_stream_profiles() if p.stream_type() == kind and p.format() in fmts
                         and p.is_video_stream_profile()]
                if cands and kind not in picked:
                    picked[kind] = (sensor, min(cands, key=lambda p: _profile_rank(p, width, height, fps)))
        if rs.stream.depth not in picked or rs.stream.color not in picked:
            missing = " and ".join(n for k, n in ((rs.stream.depth, "depth z16"), (rs.stream.color, "colour rgb8/bgr8"))
                                   if k not in picked)
            raise SourceError(f"{self.uri}: the device has no {missing} stream; HPT4M needs depth and colour")
        return picked[rs.stream.depth], picked[rs.stream.color]

    def _wait(self, playback=None):
        """The next new depth + colour pair from the syncer (see _pair), or None after timeout s of silence;
        with a playback, None as soon as it has stopped at the end of the file and the syncer is empty."""
        import time

        unpaired, deadline = 0, time.monotonic() + self._timeout_ms / 1000
        while unpaired < MAX_UNPAIRED:
            try:
                ok, frames = self._sync.try_wait_for_frames(POLL_MS if playback is not None else self._timeout_ms)
            except RuntimeError as e:
                raise SourceError(f"{self.uri}: the RealSense stream stopped ({e})") from None
            if not ok:
                ended = playback is None or playback.current_status() == self._rs.playback_status.stopped
                if ended or time.monotonic() > deadline:
                    return None
                continue
            pair = self._pair(frames)
            if pair is not None:
                return pair
            unpaired += 1
        raise SourceError(f"{self.uri}: {MAX_UNPAIRED} framesets in a row lacked depth or colour; is a stream stalled?")

    def _close_streams(self) -> None:
        for s in getattr(self, "_sensors", []):
            for step in (s.stop, s.close):
                try:
                    step()
                except RuntimeError:  # stopped or closed already
                    pass
        self._sensors = []


    def info(self) -> dict:
        d = super().info()
        d["device"] = "  ".join(f"{k}={v}" for k, v in self.device.items())
        d["streams"] = ", ".join(self.streams)
        d["depth_scale_m"] = self.depth_scale
        return d


