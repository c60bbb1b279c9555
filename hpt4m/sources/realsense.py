"""Intel RealSense input through `pyrealsense2`: live devices and the SDK's own recordings.

  realsense:            the first RealSense device;   realsense:SERIAL  the device with that serial number
  PATH.db3              a recording by the current SDK's recorder (ROS2 sqlite bag, one file)
  PATH.bag              a recording by older RealSense Viewers / SDKs (ROS1 bag with /file_version)

Depth is aligned to colour by the SDK (`rs.align`), so frames are registered and carry the colour stream's
intrinsics; the depth scale comes from the device (or the recording). Both recordings are played by the SDK's
playback (not by sources/rosbag.py: `rosbags` cannot open a lone .db3 without its metadata.yaml, and the SDK
stores images compressed and depth units as an option), one pass at open to count and index the frames, so
they are seekable.

Live devices are opened sensor by sensor into one `rs.syncer` (as the SDK's pipeline does inside) so that an
`rs.software_device` made in this process (`SoftwareCamera`, for tests and demos) streams exactly like a camera.
The syncer hands out the first frames unpaired while it learns the streams; those are passed over.
pyrealsense2 is optional (the `[realsense]` extra) and imported only when a RealSense source is opened.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any, Optional

import numpy as np
from numpy.typing import NDArray

from ..errors import DependencyError, FrameError, SourceError
from ..types import Frame, Intrinsics
from . import register_path_kind, register_scheme
from .base import FrameSource

log = logging.getLogger(__name__)
INSTALL_HINT = "pip install pyrealsense2==2.59.1.11053 (or pip install -e '.[realsense]')"
_SOFTWARE: dict[str, "SoftwareCamera"] = {}  # software devices of this process, by serial (see SoftwareCamera)
MAX_UNPAIRED = 30  # framesets without both streams passed over before a live source gives up
POLL_MS = 50  # how often a playback's end is checked while waiting for a frame
SYNC_QUEUE = 10  # framesets the syncer holds for a slow reader (a third of a second at 30 fps) before it drops


def _rs():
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


class _RealSenseBase(FrameSource):
    """What live and recorded RealSense sources share: aligning a frameset to colour and making a Frame."""

    registered = True

    def _init_common(self, uri: str) -> None:
        self._rs = _rs()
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


class RealSenseDevice(_RealSenseBase):
    """A live RealSense device (or a SoftwareCamera of this process): depth z16 + colour, aligned to colour."""

    def __init__(self, serial: str = "", *, width: Optional[int] = None, height: Optional[int] = None,
                 fps: Optional[int] = None, timeout: float = 2.0) -> None:
        super().__init__()
        self._init_common(f"realsense:{serial}")
        self.kind, self.is_live = "realsense", True
        self._timeout_ms = int(timeout * 1000)
        self._open_streams(self._find(serial), width, height, fps)

    def _find(self, serial: str):
        rs = self._rs
        if serial in _SOFTWARE:
            return _SOFTWARE[serial].device
        devices = list(rs.context().query_devices())
        serials = [d.get_info(rs.camera_info.serial_number) for d in devices if d.supports(rs.camera_info.serial_number)]
        if not serial and devices:
            return devices[0]
        for d, s in zip(devices, serials):
            if s == serial:
                return d
        soft = ", ".join(_SOFTWARE) or "none"
        seen = ", ".join(serials) or "none"
        what = f"with serial {serial} (connected: {seen}" if serial else "connected (none found"
        raise SourceError(f"{self.uri}: no RealSense device {what}; software devices: {soft}); "
                          "is the camera plugged in (USB 3) and not held by another program?")

    def _read(self) -> Optional[Frame]:
        while self._sensors:
            pair = self._wait()
            if pair is None:
                raise SourceError(f"{self.uri}: no frame in {self._timeout_ms / 1000:g} s; the device stopped or was "
                                  "unplugged (frames read so far are kept)")
            f = self._frame(pair)
            if f is not None:
                return f
        return None

    def _close(self) -> None:
        self._close_streams()


class RealSenseRecording(_RealSenseBase):
    """A RealSense recording (.db3 or .bag) played by the SDK, frame by frame (not real time); seekable."""

    seekable = True

    def __init__(self, path: Path, *, realtime: bool = False, timeout: float = 2.0) -> None:
        super().__init__()
        self._init_common(str(path))
        self.kind = "realsense-" + path.suffix.lower().lstrip(".")
        self.realtime = realtime
        self._path, self._timeout_ms = path, int(timeout * 1000)
        self._start()
        n = 0  # one pass to count the frames (the SDK knows the duration, not the frame count)
        while self._wait(self._playback) is not None:
            n += 1
        if n == 0:
            self.close()
            raise SourceError(f"{path}: the recording holds no frame with both depth and colour")
        self.frame_count = n
        self._rewind()

    def _start(self) -> None:
        """Load the file and stream it from its start, every frame (not real time: the playback waits for us)."""
        try:
            dev = self._rs.context().load_device(str(self._path))
        except RuntimeError as e:
            raise SourceError(f"{self._path}: not a RealSense recording the SDK can play ({e})") from None
        self._playback = dev.as_playback()
        self._playback.set_real_time(False)
        self._open_streams(dev, playback=self._playback)
        self._pos = 0

    def _rewind(self) -> None:
        """Back to the first frame: a fresh playback (frames the syncer holds would still come after a seek)."""
        self._close_streams()
        self._start()
        self._pace_t0 = None

    def _read(self) -> Optional[Frame]:
        while self._sensors and self._pos < (self.frame_count or 0):
            pair = self._wait(self._playback)
            if pair is None:
                break
            self._index = self._pos
            self._pos += 1
            f = self._frame(pair)
            if f is not None:
                return f
            self.skipped.append((self._index, "first frame came unpaired and needs aligning"))
        return None

    def _seek(self, index: int) -> None:
        """Frame `index`: rewind when it lies behind, then read forward to it (the SDK seeks by file time, and
        where a frame lies in the file is not its timestamp)."""
        if index < self._pos:
            self._rewind()
        while self._pos < index:
            if self._wait(self._playback) is None:
                raise SourceError(f"{self.uri}: playback ended before frame {index}")
            self._pos += 1

    def _close(self) -> None:
        self._close_streams()


class SoftwareCamera:
    """An SDK `software_device` with a depth (z16) and a colour (rgb8) sensor whose frames you push.

    While it exists, `realsense:SERIAL` (this process only) opens it like a camera; `record(path)` makes the SDK's
    recorder write what it streams to a .db3. For tests and demos without a camera.
    """

    def __init__(self, intrinsics: Intrinsics, *, depth_intrinsics: Optional[Intrinsics] = None,
                 serial: str = "HPT4M-SW-0", name: str = "HPT4M software camera", fps: int = 30,
                 depth_units: float = 0.001) -> None:
        """intrinsics: the colour camera's; depth_intrinsics: the depth camera's (default: the same, so depth is
        registered already; another size or focal length makes sources align it). The two share one origin."""
        rs = self._rs = _rs()
        self.intrinsics, self.serial, self.fps, self.depth_units = intrinsics, serial, fps, depth_units
        self.depth_intrinsics = depth_intrinsics or intrinsics
        self.device = rs.software_device()
        self.device.register_info(rs.camera_info.name, name)
        self.device.register_info(rs.camera_info.serial_number, serial)
        self._depth = self.device.add_sensor("Stereo Module")
        self._color = self.device.add_sensor("RGB Camera")
        self._profiles = {}
        for uid, (sensor, stream, fmt, bpp, k) in enumerate((
                (self._depth, rs.stream.depth, rs.format.z16, 2, self.depth_intrinsics),
                (self._color, rs.stream.color, rs.format.rgb8, 3, intrinsics))):
            ri = rs.intrinsics()
            ri.width, ri.height, ri.fx, ri.fy, ri.ppx, ri.ppy = k.width, k.height, k.fx, k.fy, k.cx, k.cy
            ri.model, ri.coeffs = rs.distortion.none, [0.0] * 5
            vs = rs.video_stream()
            vs.type, vs.index, vs.uid, vs.width, vs.height = stream, 0, uid, k.width, k.height
            vs.fps, vs.bpp, vs.fmt, vs.intrinsics = fps, bpp, fmt, ri
            self._profiles[stream] = sensor.add_video_stream(vs, True).as_video_stream_profile()
        self._depth.add_read_only_option(rs.option.depth_units, depth_units)
        identity = rs.extrinsics()
        identity.rotation, identity.translation = [1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0], [0.0, 0.0, 0.0]
        self._profiles[rs.stream.depth].register_extrinsics_to(self._profiles[rs.stream.color], identity)
        self._recorder = None
        self._number = 0
        _SOFTWARE[serial] = self

    def record(self, path: Path) -> None:
        """Record what the device streams from now on into `path` (.db3) with the SDK's recorder."""
        try:
            self._recorder = self._rs.recorder(str(path), self.device)
        except RuntimeError as e:
            raise SourceError(f"{path}: the RealSense recorder cannot write here ({e})") from None

    def wait_until_opened(self, timeout: float = 10.0) -> bool:
        """Wait until a source has opened both sensors (frames pushed before are lost, as a camera's are when
        nobody streams); our sources start them right after opening. False on timeout."""
        import time

        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if self._depth.get_active_streams() and self._color.get_active_streams():
                time.sleep(0.05)  # the start follows the open
                return True
            time.sleep(0.01)
        return False

    def push(self, color: NDArray[np.uint8], depth_m: NDArray[np.float32], timestamp: float) -> int:
        """Send one colour (H, W, 3) uint8 RGB + depth (h, w) metres frame pair (sizes of the two intrinsics) at
        `timestamp` s on the device clock; returns its frame number. Depth is quantised to the depth units.
        The clock must start near 0, as a camera's does: the SDK's syncer stalls on a software device whose
        first timestamp lies far from 0 (seen with SDK 2.59)."""
        rs = self._rs
        for arr, k, what in ((color, self.intrinsics, "colour"), (depth_m, self.depth_intrinsics, "depth")):
            if np.shape(arr)[:2] != (k.height, k.width):
                raise FrameError(f"{what} image is {np.shape(arr)}, the software camera streams {k.width}x{k.height}")
        depth = np.round(np.asarray(depth_m, np.float64) / self.depth_units).clip(0, 65535).astype(np.uint16)
        n = self._number
        for sensor, stream, px, bpp in ((self._depth, rs.stream.depth, depth, 2),
                                        (self._color, rs.stream.color, np.ascontiguousarray(color, np.uint8), 3)):
            f = rs.software_video_frame()
            f.pixels, f.bpp, f.stride = px, bpp, px.shape[1] * bpp
            f.timestamp, f.domain, f.frame_number = timestamp * 1e3, rs.timestamp_domain.hardware_clock, n
            f.profile = self._profiles[stream]
            sensor.on_video_frame(f)
        self._number += 1
        return n

    def close(self) -> None:
        """Finish the recording (the file is complete once this returns) and forget the device."""
        self._recorder = None
        _SOFTWARE.pop(self.serial, None)


def open_device(rest: str, **options: Any) -> RealSenseDevice:
    options = dict(options)
    options.pop("realtime", None)
    kw = {k: int(options.pop(k)) for k in ("width", "height", "fps") if k in options}
    timeout = float(options.pop("timeout", 2.0))
    if options:
        raise SourceError(f"realsense:{rest}: unknown option(s) for a RealSense device: {', '.join(options)}")
    return RealSenseDevice(rest, timeout=timeout, **kw)


def _is_realsense_recording(path: Path) -> bool:
    """A .db3 or .bag written by the RealSense SDK: it holds the SDK's /file_version topic."""
    if not path.is_file() or path.suffix.lower() not in (".db3", ".bag"):
        return False
    try:
        with open(path, "rb") as fh:
            head = fh.read(1 << 20)
    except OSError:
        return False
    return b"/file_version" in head or b"/FILE_VERSION" in head


def open_recording(path: Path, **options: Any) -> RealSenseRecording:
    realtime = bool(options.pop("realtime", False))
    if options:
        raise SourceError(f"{path}: unknown option(s) for a RealSense recording: {', '.join(options)}")
    return RealSenseRecording(Path(path), realtime=realtime)


register_scheme("realsense", open_device)
register_path_kind("realsense", _is_realsense_recording, open_recording)
