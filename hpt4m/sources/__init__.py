"""Frame sources: one function, open_source(uri), opens every kind of input.

URIs:
  openni2:            first OpenNI2 device;  openni2:URI  a given device (e.g. openni2:Dummy)
  realsense:          first RealSense device;  realsense:SERIAL  a given one (pyrealsense2)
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
from .base import READ_AHEAD, FrameSource

__all__ = ["READ_AHEAD", "FrameSource", "open_source", "register_scheme", "register_path_kind"]

# scheme -> opener(rest_of_uri, **options); path kinds are tried in order: (probe(path) -> bool, opener(path, **options))
_SCHEMES: dict[str, Callable[..., FrameSource]] = {}
_PATH_KINDS: list[tuple[str, Callable[[Path], bool], Callable[..., FrameSource]]] = []


def register_scheme(scheme: str, opener: Callable[..., FrameSource]) -> None:
    _SCHEMES[scheme] = opener


def register_path_kind(name: str, probe: Callable[[Path], bool], opener: Callable[..., FrameSource]) -> None:
    _PATH_KINDS.append((name, probe, opener))


_LOADED = False


def _load_builtin() -> None:
    # Each reader module registers itself on import; a reader whose module is absent is simply not offered.
    # (A flag, not "registry empty": importing one reader module directly registers only that reader.)
    import importlib

    global _LOADED
    _LOADED = True

    for mod in ("synthetic", "openni2", "realsense", "rosbag", "tum", "recording", "image_folder"):
        try:
            importlib.import_module(f"{__name__}.{mod}")
        except ModuleNotFoundError as e:
            if e.name != f"{__name__}.{mod}":
                raise


def open_source(uri: str, **options: Any) -> FrameSource:
    """Open any frame source by URI or path (see the module docstring). Raises SourceError with the reason.

    The source remembers (uri, options) in `open_args`, so FrameSource.reopen() can open it again.
    """
    src = _open(str(uri), dict(options))
    src.open_args = (str(uri), dict(options))
    return src


def _open(uri: str, options: dict) -> FrameSource:
    if not _LOADED:
        _load_builtin()
    scheme, sep, rest = uri.partition(":")
    if sep and scheme in _SCHEMES and not (len(scheme) == 1 and Path(uri).exists()):
        return _SCHEMES[scheme](rest, **options)
    if sep and len(scheme) > 1 and not Path(uri).exists() and "/" not in scheme:
        known = ", ".join(sorted(s + ":" for s in _SCHEMES)) or "none"
        raise SourceError(f"{uri}: unknown source scheme '{scheme}:'; known schemes: {known}, or a file/folder path")
    path = Path(uri).expanduser()
    if not path.exists():
        raise SourceError(f"{uri}: no such file or folder")
    for _name, probe, opener in _PATH_KINDS:
        if probe(path):
            return opener(path, **options)
    kinds = ", ".join(n for n, _, _ in _PATH_KINDS)
    raise SourceError(f"{uri}: not a recognised RGB-D source (tried: {kinds})")
