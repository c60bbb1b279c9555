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

This module is the entry point (the `realsense:` scheme and the recording probe); the work is split one job a
module: realsense_stream.py (SDK loading, stream choice, pairing, alignment), realsense_device.py (live devices),
realsense_playback.py (recordings), realsense_software.py (SoftwareCamera and the table the device lookup asks).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..errors import SourceError
from . import register_path_kind, register_scheme
from .realsense_device import RealSenseDevice
from .realsense_playback import RealSenseRecording
from .realsense_software import SoftwareCamera
from .realsense_stream import INSTALL_HINT, device_info, same_geometry

__all__ = ["RealSenseDevice", "RealSenseRecording", "SoftwareCamera", "INSTALL_HINT", "device_info", "same_geometry",
           "open_device", "open_recording"]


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
