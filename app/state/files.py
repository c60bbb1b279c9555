"""What the workbench names, writes and may open: snapshot and crop names, the PLY of a snapshot, the source picker."""

from __future__ import annotations

import re
import time
from pathlib import Path
from typing import Optional

import numpy as np
from numpy.typing import NDArray

from hpt4m.errors import ConfigError


def write_ply(path: str | Path, points: NDArray, colors: NDArray[np.uint8], heat: Optional[NDArray] = None) -> Path:
    """Binary little-endian PLY of (N, 3) points with (N, 3) uint8 colours and an optional (N,) float heat."""
    points = np.asarray(points, np.float32).reshape(-1, 3)
    colors = np.asarray(colors, np.uint8).reshape(-1, 3)
    fields = [("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("red", "u1"), ("green", "u1"), ("blue", "u1")]
    if heat is not None:
        fields.append(("heat", "<f4"))
    rec = np.empty(len(points), dtype=fields)
    rec["x"], rec["y"], rec["z"] = points.T
    rec["red"], rec["green"], rec["blue"] = colors.T
    if heat is not None:
        rec["heat"] = np.asarray(heat, np.float32).reshape(-1)
    ply_type = {"<f4": "float", "u1": "uchar"}
    header = "ply\nformat binary_little_endian 1.0\n" + f"element vertex {len(points)}\n"
    header += "".join(f"property {ply_type[t]} {n}\n" for n, t in fields) + "end_header\n"
    path = Path(path)
    with open(path, "wb") as f:
        f.write(header.encode("ascii"))
        f.write(rec.tobytes())
    return path


def timestamped_name(prefix: str, now: Optional[float] = None) -> str:
    """prefix-YYYYmmdd-HHMMSS-mmm, a folder name that sorts by time."""
    now = time.time() if now is None else now
    return f"{prefix}-{time.strftime('%Y%m%d-%H%M%S', time.localtime(now))}-{int(now * 1000) % 1000:03d}"


def safe_class_name(name: str) -> str:
    """A class name usable as a folder name (training crops DIR/CLASS/*.png); raises ConfigError if empty."""
    clean = re.sub(r"[^A-Za-z0-9_-]+", "_", name.strip()).strip("_")
    if not clean:
        raise ConfigError(f"class name {name!r}: use letters, digits, '_' or '-'")
    return clean


def source_choices(scenes: list[str], scenes_dir: str | Path, recordings_dir: str | Path) -> list[str]:
    """What the browser's source picker may open: configured scenes that exist, and recordings (folders with
    meta.yaml) directly inside the configured recordings folder. Nothing else is ever opened from the browser."""
    out = [f"synthetic:{s}" for s in scenes if (Path(scenes_dir) / f"{s}.yaml").is_file()]
    rec = Path(recordings_dir)
    if rec.is_dir():
        out += [str(p) for p in sorted(rec.iterdir()) if (p / "meta.yaml").is_file()]
    return out
