"""Frame sources: one function, open_source(uri), opens every kind of input.

URIs:
  openni2:            first OpenNI2 device;  openni2:URI  a given device (e.g. openni2:Dummy)
  realsense:          first RealSense device;  realsense:SERIAL  a given one (pyrealsense2)
  ros2:               live ROS 2 Image/CameraInfo//tf topics over DDS on ROS_DOMAIN_ID;  ros2:DOMAIN  a given
                      domain   [options: color_topic, depth_topic, world_frame, camera_frame, timeout]
  PATH.db3 / PATH.bag RealSense SDK recording (before ROS bags: the file holds /file_version)
  PATH.oni            OpenNI2 recording (read by HPT4M's own ONI reader; see sources/oni_file.py)
  PATH.bag / DIR      ROS1 bag / ROS2 bag folder (sqlite3 or MCAP)   [options: color_topic, depth_topic,
                      world_frame, camera_frame: the camera pose from /tf, see sources/tf.py]
  DIR                 TUM RGB-D folder (rgb.txt, depth.txt), an HPT4M recording (meta.yaml), or
                      an image folder (color/ + depth/)
  synthetic:NAME      a shipped simulator scene (configs/scenes/NAME.yaml); PATH.yaml a scene file
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable

from ..errors import SourceError
from ..registry import Registry
from .base import READ_AHEAD, FrameSource

__all__ = ["READ_AHEAD", "FrameSource", "open_source", "register_scheme", "register_path_kind", "SCHEMES", "PATH_KINDS"]

# Every built-in reader, by reference: a reader module is imported when a URI or path first needs it (listing the
# schemes imports nothing). scheme -> opener(rest_of_uri, **options); path kinds are tried in this order:
# probe(path) -> bool, then opener(path, **options). A second registration of a name follows hpt4m.registry's rule:
# the same opener (and probe) is a no-op, another raises ConfigError unless replace=True.
SCHEMES: Registry[Callable[..., FrameSource]] = Registry("source scheme")
SCHEMES.register("synthetic", "hpt4m.sources.synthetic:open_synthetic")
SCHEMES.register("openni2", "hpt4m.sources.openni2:open_device")
SCHEMES.register("realsense", "hpt4m.sources.realsense:open_device")
SCHEMES.register("ros2", "hpt4m.sources.ros2_live:open_ros2")

PATH_KINDS: Registry[Callable[..., FrameSource]] = Registry("source path kind")
for _name, _module, _probe, _opener in (
        ("scene", "synthetic", "_is_scene_file", "open_scene_file"),
        ("oni", "openni2", "is_oni", "open_oni"),
        ("realsense", "realsense", "_is_realsense_recording", "open_recording"),  # before rosbag: both read .bag
        ("rosbag", "rosbag", "_is_bag", "open_rosbag"),
        ("tum", "tum", "probe_tum", "open_tum"),
        ("recording", "recording", "probe_recording", "open_recording"),
        ("image_folder", "image_folder", "probe_image_folder", "open_image_folder")):
    PATH_KINDS.register(_name, f"{__name__}.{_module}:{_opener}", probe=f"{__name__}.{_module}:{_probe}")


def register_scheme(scheme: str, opener: Callable[..., FrameSource], *, replace: bool = False) -> None:
    """Open URIs `scheme:REST` with opener(REST, **options)."""
    SCHEMES.register(scheme, opener, replace=replace)


def register_path_kind(name: str, probe: Callable[[Path], bool], opener: Callable[..., FrameSource], *,
                       replace: bool = False) -> None:
    """Open a path for which probe(path) is true with opener(path, **options); kinds are tried in registration order."""
    PATH_KINDS.register(name, opener, replace=replace, probe=probe)


def open_source(uri: str, *, limits: Any = None, **options: Any) -> FrameSource:
    """Open any frame source by URI or path (see the module docstring). Raises SourceError with the reason.

    limits: the config's `source` section (hpt4m.config.SourceConfig): the largest image and record the reader
    decodes (hpt4m.sources.limits); None = its defaults.
    The source remembers (uri, options) in `open_args`, so FrameSource.reopen() can open it again.
    """
    from .limits import using

    with using(limits):
        src = _open(str(uri), dict(options))
    src.open_args = (str(uri), dict(options, **({"limits": limits} if limits is not None else {})))
    return src


def _open(uri: str, options: dict) -> FrameSource:
    scheme, sep, rest = uri.partition(":")
    if sep and scheme in SCHEMES and not (len(scheme) == 1 and Path(uri).exists()):
        return SCHEMES.get(scheme)(rest, **options)
    if sep and len(scheme) > 1 and not Path(uri).exists() and "/" not in scheme:
        known = ", ".join(sorted(s + ":" for s in SCHEMES.names())) or "none"
        raise SourceError(f"{uri}: unknown source scheme '{scheme}:'; known schemes: {known}, or a file/folder path")
    path = Path(uri).expanduser()
    if not path.exists():
        raise SourceError(f"{uri}: no such file or folder")
    for name in PATH_KINDS.names():
        try:
            probe = PATH_KINDS.extra(name, "probe")
        except ModuleNotFoundError as e:  # the reader's own module is absent (a trimmed install): not offered
            if not (e.name or "").startswith(f"{__name__}."):
                raise
            continue
        if probe(path):
            return PATH_KINDS.get(name)(path, **options)
    kinds = ", ".join(PATH_KINDS.names())
    raise SourceError(f"{uri}: not a recognised RGB-D source (tried: {kinds})")
