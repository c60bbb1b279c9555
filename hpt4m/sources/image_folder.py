"""Image-folder RGB-D input (`color/` + `depth/`), and the file-pair reader the TUM and recording readers share.

Depth formats (option `depth_format`):
  mm      16-bit PNG/PGM in millimetres (Kinect, Redwood, slambook)    [default]
  tum     16-bit PNG at 5000 per metre (TUM RGB-D)
  nyu     NYU Depth v2 raw Kinect disparity PGM: metres = 351.3 / (1092.5 - d)
  sun3d   SUN3D 16-bit with rotated bits: mm = (d >> 3) | (d << 13)
`depth_scale` (units per metre) overrides the scale of mm/tum.
Intrinsics come from options fx/fy/cx/cy, else `intrinsics.yaml` / `camera.json` / `camera_*.json` in the folder
(Open3D's column-major `intrinsic_matrix` or plain fx, fy, cx, cy keys), else Kinect v1 defaults (noted in info).
"""

from __future__ import annotations

import json
import logging
from pathlib import Path
from typing import Any, Callable, Optional, Sequence

import cv2
import numpy as np
import yaml

from ..errors import FrameError, SourceError
from ..types import Frame, Intrinsics, check_frame_arrays
from .base import IndexedFrameSource
from .limits import check_image_file, current

log = logging.getLogger(__name__)

COLOR_EXT = (".png", ".jpg", ".jpeg", ".ppm", ".bmp")
DEPTH_EXT = (".png", ".pgm", ".tif", ".tiff")
DEPTH_FORMATS = ("mm", "tum", "nyu", "sun3d")
# Kinect v1 / PrimeSense 640x480 (the Open3D / Redwood default camera)
KINECT_V1 = dict(fx=525.0, fy=525.0, cx=319.5, cy=239.5)


def decode_depth(raw: np.ndarray, depth_format: str = "mm", depth_scale: Optional[float] = None) -> np.ndarray:
    """(H, W) uint16 image in `depth_format` -> (H, W) float32 metres, 0 where there is no return."""
    if depth_format not in DEPTH_FORMATS:
        raise SourceError(f"unknown depth_format {depth_format!r}; use one of {', '.join(DEPTH_FORMATS)}")
    if raw.ndim != 2 or raw.dtype != np.uint16:
        raise FrameError(f"depth image must be single-channel 16-bit, got {raw.shape} {raw.dtype}; "
                         "save depth as 16-bit PNG/PGM")
    if depth_format == "nyu":
        d = raw.astype(np.float32)
        with np.errstate(divide="ignore"):
            m = 351.3 / (1092.5 - d)
        # 2047 is the Kinect's "no disparity" code; the model is only valid for positive, finite ranges
        m[(raw >= 2047) | ~np.isfinite(m) | (m <= 0) | (m > 20)] = 0
        return m.astype(np.float32)
    if depth_format == "sun3d":
        raw = ((raw >> 3) | (raw << 13)).astype(np.uint16)
    scale = depth_scale or (5000.0 if depth_format == "tum" else 1000.0)
    return (raw.astype(np.float32) / np.float32(scale)).astype(np.float32)


def read_color(path: Path, limits=None) -> np.ndarray:
    """(H, W, 3) uint8 RGB from an image file; FrameError when it does not decode, or its header claims more
    than source.max_image_pixels (limits: a SourceConfig, default the current limits)."""
    check_image_file(path, limits if limits is not None else current())
    img = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if img is None:
        raise FrameError(f"{path}: colour image missing or corrupt")
    return cv2.cvtColor(img, cv2.COLOR_BGR2RGB)


def read_depth_raw(path: Path, limits=None) -> np.ndarray:
    check_image_file(path, limits if limits is not None else current())
    raw = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if raw is None:
        raise FrameError(f"{path}: depth image missing or corrupt")
    return raw


def image_size(path: Path) -> tuple[int, int]:
    """(width, height) of an image file (decodes it once); SourceError when it does not decode or is too large."""
    try:
        check_image_file(path, current())
    except FrameError as e:
        raise SourceError(str(e)) from None
    img = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if img is None:
        raise SourceError(f"{path}: cannot decode the first image; is the file corrupt?")
    return img.shape[1], img.shape[0]


def number_option(options: dict, key: str, default: Optional[float], where: str, *, low: float = 0.0,
                  high: float = 1e9) -> Optional[float]:
    """options.pop(key) as a float in (low, high]; SourceError naming the option otherwise (None: the default)."""
    v = options.pop(key, default)
    if v is None:
        return default
    if isinstance(v, bool) or not isinstance(v, (int, float, str)):
        raise SourceError(f"{where}: option {key} must be a number, got {v!r}")
    try:
        x = float(v)
    except ValueError:
        raise SourceError(f"{where}: option {key} must be a number, got {v!r}") from None
    if not (low < x <= high):
        raise SourceError(f"{where}: option {key} must be in ({low:g}, {high:g}], got {v!r}")
    return x


def checked_intrinsics(d: Any, where: str, width: Optional[int] = None, height: Optional[int] = None) -> Intrinsics:
    """Intrinsics from a mapping with fx, fy, cx, cy (pixels) and width, height (or the given ones); SourceError
    naming `where` unless the sizes are positive integers and the focal lengths positive finite numbers."""
    if not isinstance(d, dict):
        raise SourceError(f"{where}: expected a mapping with fx, fy, cx, cy, got {type(d).__name__}")
    missing = [k for k in ("fx", "fy", "cx", "cy") if k not in d]
    if missing:
        raise SourceError(f"{where}: missing {', '.join(missing)}; give fx, fy, cx, cy in pixels")
    w, h = d.get("width", width), d.get("height", height)
    for k, v in (("width", w), ("height", h)):
        if isinstance(v, bool) or not isinstance(v, int) or not 0 < v <= 1_000_000:
            raise SourceError(f"{where}: {k} must be a positive whole number of pixels, got {v!r}")
    vals = {}
    for k in ("fx", "fy", "cx", "cy"):
        v = d[k]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v):
            raise SourceError(f"{where}: {k} must be a finite number of pixels, got {v!r}")
        vals[k] = float(v)
    if vals["fx"] <= 0 or vals["fy"] <= 0:
        raise SourceError(f"{where}: fx and fy must be positive, got {vals['fx']!r}, {vals['fy']!r}")
    return Intrinsics(int(w), int(h), vals["fx"], vals["fy"], vals["cx"], vals["cy"])


def load_intrinsics_file(folder: Path, width: int, height: int) -> Optional[tuple[Intrinsics, str]]:
    """Intrinsics from intrinsics.yaml / camera.json / camera_*.json in `folder`, with the file name; None if absent."""
    cands = [folder / "intrinsics.yaml", folder / "intrinsics.yml", folder / "camera.json"] + sorted(folder.glob("camera_*.json"))
    for p in cands:
        if not p.is_file():
            continue
        try:
            d = yaml.safe_load(p.read_text()) if p.suffix in (".yaml", ".yml") else json.loads(p.read_text())
        except (yaml.YAMLError, json.JSONDecodeError, UnicodeDecodeError) as e:
            raise SourceError(f"{p}: malformed intrinsics file: {e}") from None
        if not isinstance(d, dict):
            raise SourceError(f"{p}: expected a mapping with fx, fy, cx, cy (or Open3D intrinsic_matrix)")
        if "intrinsic_matrix" in d:
            try:
                m = np.asarray(d["intrinsic_matrix"], dtype=np.float64).reshape(3, 3).T  # Open3D stores column-major
            except (ValueError, TypeError):
                raise SourceError(f"{p}: intrinsic_matrix must be 9 numbers (Open3D's column-major 3x3)") from None
            d = dict(d, fx=m[0, 0], fy=m[1, 1], cx=m[0, 2], cy=m[1, 2])
        intr = checked_intrinsics(d, str(p), width, height)
        w, h = intr.width, intr.height
        if (w, h) != (width, height):
            intr = intr.scaled(width, height)
        return intr, p.name
    return None


def resolve_intrinsics(folder: Path, width: int, height: int, options: dict, default: dict, default_name: str) -> tuple[Intrinsics, str]:
    """Options fx/fy/cx/cy, else a file in the folder, else `default` (scaled from 640x480). Returns (intrinsics, note)."""
    given = {k: options.pop(k) for k in ("fx", "fy", "cx", "cy") if k in options}
    if given:
        if len(given) != 4:
            raise SourceError(f"give all of fx, fy, cx, cy or none; got only {', '.join(given)}")
        return checked_intrinsics(given, "fx/fy/cx/cy options", width, height), "intrinsics from options"
    found = load_intrinsics_file(folder, width, height)
    if found:
        return found[0], f"intrinsics from {found[1]}"
    intr = Intrinsics(640, 480, default["fx"], default["fy"], default["cx"], default["cy"])
    if (width, height) != (640, 480):
        intr = intr.scaled(width, height)
    return intr, (f"no intrinsics file: using {default_name} defaults; put intrinsics.yaml "
                  "(fx, fy, cx, cy) in the folder or pass fx/fy/cx/cy options")


class PairedFileSource(IndexedFrameSource):
    """Frames from a list of (timestamp, colour file, depth file); a corrupt pair is skipped and logged."""

    def __init__(self, uri: str, items: Sequence[tuple[float, Path, Path]], intrinsics: Intrinsics, *,
                 depth_decoder: Callable[[np.ndarray], np.ndarray], fps: Optional[float] = None,
                 realtime: bool = False, note: str = "") -> None:
        super().__init__()
        if not items:
            raise SourceError(f"{uri}: no colour/depth frame pairs found")
        self.uri = uri
        self._items = list(items)
        self._decode = depth_decoder
        self.limits = current()  # kept: frames load later, on the read-ahead worker
        self.intrinsics = intrinsics
        self.frame_count = len(self._items)
        self.realtime = realtime
        self.note = note
        ts = np.array([t for t, _, _ in self._items])
        if fps is None:
            dt = np.diff(ts)
            fps = float(1.0 / np.median(dt)) if len(dt) and np.median(dt) > 0 else 30.0
        self.fps = fps

    def load(self, i: int) -> Frame:
        """Frame `i` (FrameError if its files are missing, corrupt or of different sizes)."""
        t, cp, dp = self._items[i]
        color = read_color(cp, self.limits)
        depth = self._decode(read_depth_raw(dp, self.limits))
        check_frame_arrays(color, depth)
        if color.shape[:2] != (self.intrinsics.height, self.intrinsics.width):
            raise FrameError(f"{cp}: frame is {color.shape[1]}x{color.shape[0]}, the source is "
                             f"{self.intrinsics.width}x{self.intrinsics.height}")
        return Frame(color=color, depth=depth, intrinsics=self.intrinsics, timestamp=float(t), index=i,
                     registered=self.registered)

    def info(self) -> dict:
        d = super().info()
        if self.note:
            d["note"] = self.note
        return d


def _stem_key(p: Path) -> tuple:
    s = p.stem
    return (0, int(s), s) if s.isdigit() else (1, 0, s)


def _images(folder: Path, exts: tuple) -> list[Path]:
    return sorted((p for p in folder.iterdir() if p.suffix.lower() in exts), key=_stem_key)


def probe_image_folder(path: Path) -> bool:
    # a recording (meta.yaml) or TUM folder (rgb.txt) may also hold color/ and depth/: their own readers win
    return (path.is_dir() and (path / "color").is_dir() and (path / "depth").is_dir()
            and not (path / "meta.yaml").exists() and not (path / "rgb.txt").exists())


def open_image_folder(path: Path, **options: Any) -> PairedFileSource:
    """`color/` + `depth/` images paired by file name (or by order when names differ)."""
    options = dict(options)
    realtime = bool(options.pop("realtime", False))
    fmt = options.pop("depth_format", "mm")
    scale = number_option(options, "depth_scale", None, str(path))
    fps = number_option(options, "fps", 30.0, str(path), high=10_000.0)
    colors, depths = _images(path / "color", COLOR_EXT), _images(path / "depth", DEPTH_EXT)
    if not colors or not depths:
        raise SourceError(f"{path}: color/ has {len(colors)} images and depth/ {len(depths)}; both need some "
                          f"(colour {', '.join(COLOR_EXT)}; depth 16-bit {', '.join(DEPTH_EXT)})")
    by_stem = {p.stem: p for p in depths}
    if all(c.stem in by_stem for c in colors):
        pairs = [(c, by_stem[c.stem]) for c in colors]
    elif len(colors) == len(depths):
        pairs = list(zip(colors, depths))
    else:
        raise SourceError(f"{path}: {len(colors)} colour and {len(depths)} depth images whose names do not match; "
                          "name each pair alike (color/0001.png + depth/0001.png)")
    w, h = image_size(pairs[0][0])
    intr, note = resolve_intrinsics(path, w, h, options, KINECT_V1, "Kinect v1")
    if options:
        raise SourceError(f"{path}: unknown option(s) for an image folder: {', '.join(options)}")
    if not isinstance(fmt, str) or fmt not in DEPTH_FORMATS:
        raise SourceError(f"{path}: unknown depth_format {fmt!r}; use one of {', '.join(DEPTH_FORMATS)}")
    items = [(i / fps, c, d) for i, (c, d) in enumerate(pairs)]
    src = PairedFileSource(str(path), items, intr, depth_decoder=lambda raw: decode_depth(raw, fmt, scale),
                           fps=fps, realtime=realtime, note=note)
    src.kind = "image_folder"
    return src
