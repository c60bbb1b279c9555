"""TUM RGB-D benchmark folders: rgb.txt + depth.txt listing timestamped PNGs, depth at 5000 per metre."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import SourceError
from .image_folder import PairedFileSource, decode_depth, image_size, number_option, resolve_intrinsics

# TUM freiburg1 (the benchmark's published calibration of its first Kinect)
TUM_FR1 = dict(fx=517.3, fy=516.5, cx=318.6, cy=255.3)


def read_list(path: Path) -> list[tuple[float, Path]]:
    """Parse a TUM list file ('timestamp filename' per line, '#' comments) into (seconds, absolute path)."""
    out = []
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as e:
        raise SourceError(f"{path}: not a UTF-8 text list (byte {e.start}); expected 'timestamp filename' lines") from None
    for n, line in enumerate(text.splitlines(), 1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        parts = line.split()
        try:
            t = float(parts[0])
            if not math.isfinite(t):
                raise ValueError
            out.append((t, path.parent / parts[1]))
        except (ValueError, IndexError):
            raise SourceError(f"{path}:{n}: expected 'timestamp filename' with a finite timestamp in seconds, "
                              f"got {line!r}") from None
    return out


def associate(rgb: list[tuple[float, Path]], depth: list[tuple[float, Path]], max_dt: float) -> list[tuple[float, Path, Path]]:
    """Pair each colour image with the nearest-in-time depth image (within max_dt s, each depth used once)."""
    if not depth:
        return []
    dts = np.array([t for t, _ in depth])
    used: set[int] = set()
    pairs = []
    for t, cp in rgb:
        j = int(np.argmin(np.abs(dts - t)))
        if abs(dts[j] - t) <= max_dt and j not in used:
            used.add(j)
            pairs.append((t, cp, depth[j][1]))
    return pairs


def probe_tum(path: Path) -> bool:
    return path.is_dir() and (path / "rgb.txt").is_file() and (path / "depth.txt").is_file()


def open_tum(path: Path, **options: Any) -> PairedFileSource:
    options = dict(options)
    realtime = bool(options.pop("realtime", False))
    max_dt = number_option(options, "max_dt", 0.02, str(path))
    scale = number_option(options, "depth_scale", None, str(path))
    rgb, depth = read_list(path / "rgb.txt"), read_list(path / "depth.txt")
    pairs = associate(rgb, depth, max_dt)
    if not pairs:
        raise SourceError(f"{path}: no colour/depth pairs within {max_dt} s of each other "
                          f"({len(rgb)} colour, {len(depth)} depth entries); raise max_dt if the clocks differ")
    w, h = image_size(pairs[0][1])
    intr, note = resolve_intrinsics(path, w, h, options, TUM_FR1, "TUM freiburg1")
    if options:
        raise SourceError(f"{path}: unknown option(s) for a TUM folder: {', '.join(options)}")
    src = PairedFileSource(str(path), pairs, intr, depth_decoder=lambda raw: decode_depth(raw, "tum", scale),
                           realtime=realtime, note=note)
    src.kind = "tum"
    return src
