"""The thermal cloud as PLY: binary little-endian vertices with x y z (float32), red green blue (uchar), heat (float32).

Written by hand because Open3D's legacy PointCloud cannot carry an extra scalar per point.
"""

from __future__ import annotations

from pathlib import Path
from typing import Union

import numpy as np
from numpy.typing import NDArray

from ..errors import HPT4MError

_DTYPE = np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("red", "u1"), ("green", "u1"), ("blue", "u1"), ("heat", "<f4")])


def write_thermal_ply(path: Union[str, Path], points: NDArray, colors: NDArray, heat: NDArray) -> None:
    """Write (N, 3) points metres, (N, 3) uint8 RGB and (N,) heat to a binary PLY."""
    n = len(points)
    if np.shape(colors) != (n, 3) or np.shape(heat) != (n,):
        raise ValueError(f"PLY arrays disagree: points {np.shape(points)}, colours {np.shape(colors)}, heat {np.shape(heat)}")
    v = np.empty(n, dtype=_DTYPE)
    p = np.asarray(points, dtype=np.float32)
    c = np.asarray(colors, dtype=np.uint8)
    v["x"], v["y"], v["z"] = p[:, 0], p[:, 1], p[:, 2]
    v["red"], v["green"], v["blue"] = c[:, 0], c[:, 1], c[:, 2]
    v["heat"] = np.asarray(heat, dtype=np.float32)
    header = ("ply\nformat binary_little_endian 1.0\ncomment HPT4M thermal map (world frame, metres; heat 0..1)\n"
              f"element vertex {n}\nproperty float x\nproperty float y\nproperty float z\n"
              "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty float heat\nend_header\n")
    with open(path, "wb") as fh:
        fh.write(header.encode("ascii"))
        fh.write(v.tobytes())


def read_thermal_ply(path: Union[str, Path]) -> tuple[NDArray[np.float32], NDArray[np.uint8], NDArray[np.float32]]:
    """Read what write_thermal_ply wrote: ((N, 3) points, (N, 3) colours, (N,) heat)."""
    data = Path(path).read_bytes()
    end = data.find(b"end_header\n")
    if not data.startswith(b"ply\n") or end < 0:
        raise HPT4MError(f"{path}: not a PLY file")
    header = data[:end].decode("ascii", "replace").splitlines()
    if "format binary_little_endian 1.0" not in header:
        raise HPT4MError(f"{path}: expected a binary little-endian PLY")
    n = next(int(l.split()[2]) for l in header if l.startswith("element vertex"))
    v = np.frombuffer(data, dtype=_DTYPE, count=n, offset=end + len(b"end_header\n"))
    return np.stack([v["x"], v["y"], v["z"]], 1), np.stack([v["red"], v["green"], v["blue"]], 1), v["heat"].copy()
