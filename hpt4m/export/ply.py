"""The one PLY writer: binary little-endian vertices x y z (float32), red green blue (uchar), optional heat (float32).

Written by hand because Open3D's legacy PointCloud cannot carry an extra scalar per point. `process` writes
the thermal map's voxels as thermal.ply (exporter "thermal-ply"); the workbench snapshot writes cloud.ply and
voxels.ply with the same function.
"""

from __future__ import annotations

from pathlib import Path
from typing import Optional, Union

import numpy as np
from numpy.typing import NDArray

from ..errors import HPT4MError
from . import register_exporter
from .base import Exporter

THERMAL_COMMENT = "HPT4M thermal map (world frame, metres; heat 0..1)"

_FIELDS = [("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("red", "u1"), ("green", "u1"), ("blue", "u1")]
_PLY_TYPE = {"<f4": "float", "u1": "uchar"}


def write_ply(path: Union[str, Path], points: NDArray, colors: NDArray, heat: Optional[NDArray] = None,
              comment: Optional[str] = None) -> Path:
    """Write (N, 3) points (metres), (N, 3) uint8 RGB and an optional (N,) heat to a binary PLY; returns the path."""
    points = np.asarray(points, np.float32).reshape(-1, 3)
    colors = np.asarray(colors, np.uint8).reshape(-1, 3)
    n = len(points)
    fields = list(_FIELDS)
    if heat is not None:
        heat = np.asarray(heat, np.float32).reshape(-1)
        fields.append(("heat", "<f4"))
    if len(colors) != n or (heat is not None and len(heat) != n):
        raise ValueError(f"PLY arrays disagree: {n} points, {len(colors)} colours, "
                         f"{'no' if heat is None else len(heat)} heat values")
    rec = np.empty(n, dtype=fields)
    rec["x"], rec["y"], rec["z"] = points.T
    rec["red"], rec["green"], rec["blue"] = colors.T
    if heat is not None:
        rec["heat"] = heat
    header = "ply\nformat binary_little_endian 1.0\n" + (f"comment {comment}\n" if comment else "")
    header += f"element vertex {n}\n" + "".join(f"property {_PLY_TYPE[t]} {name}\n" for name, t in fields) + "end_header\n"
    path = Path(path)
    with open(path, "wb") as fh:
        fh.write(header.encode("ascii"))
        fh.write(rec.tobytes())
    return path


def read_ply(path: Union[str, Path]) -> tuple[NDArray[np.float32], NDArray[np.uint8], Optional[NDArray[np.float32]]]:
    """Read what write_ply wrote: ((N, 3) points, (N, 3) colours, (N,) heat or None when the file has none)."""
    data = Path(path).read_bytes()
    end = data.find(b"end_header\n")
    if not data.startswith(b"ply\n") or end < 0:
        raise HPT4MError(f"{path}: not a PLY file")
    header = data[:end].decode("ascii", "replace").splitlines()
    if "format binary_little_endian 1.0" not in header:
        raise HPT4MError(f"{path}: expected a binary little-endian PLY")
    try:
        n = next(int(line.split()[2]) for line in header if line.startswith("element vertex"))
        types = {"float": "<f4", "uchar": "u1"}
        fields = [(line.split()[2], types[line.split()[1]]) for line in header if line.startswith("property")]
        v = np.frombuffer(data, dtype=fields, count=n, offset=end + len(b"end_header\n"))
        points = np.stack([v["x"], v["y"], v["z"]], 1)
        colors = np.stack([v["red"], v["green"], v["blue"]], 1)
    except (StopIteration, KeyError, IndexError, ValueError) as e:
        raise HPT4MError(f"{path}: not a PLY file HPT4M wrote ({type(e).__name__}: {e})") from None
    return points, colors, (v["heat"].copy() if "heat" in v.dtype.names else None)


@register_exporter
class ThermalPlyExporter(Exporter):
    """thermal.ply: every voxel of the final map (cold ones keep their camera colour) with its heat."""

    name = "thermal-ply"

    def close(self, summary: dict) -> list[str]:
        rel = self.ctx.file_name("thermal.ply")
        centres, heat, colors = self.ctx.engine.thermal.voxels(min_heat=-1.0)
        write_ply(self.ctx.out_dir / rel, centres, colors, heat, comment=THERMAL_COMMENT)
        return [rel]
