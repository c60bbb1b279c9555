"""Small builders the tests share: synthetic-scene frames, known frame arrays, tiny TUM and image folders on disk,
a recorder's progress, CSV rows, hand-made ROIs and the settings several tests repeat.

Import from here (`from tests.helpers import synthetic_frames`) rather than from another test module or conftest.
"""

from __future__ import annotations

import csv
import io
import time
from pathlib import Path

import numpy as np

from hpt4m.config import STATIC_DIR
from tests.paths import REAL, REPO, SHARED  # noqa: F401  (one place for the paths too)

# the simulator's sensor with every noise source off: depth, colour and quantisation exact
NO_NOISE = {"depth_noise": {"enabled": False}, "quantisation": {"enabled": False}, "color_noise": {"enabled": False}}

# the clustered scene's robot, driving 1.2 m past the table in 4 s (ten times the shipped twin's speed)
FAST_PATH = {"camera": {"path": [{"t": 0.0, "position": [0.5, 1.9, 1.35]}, {"t": 4.0, "position": [0.5, 3.1, 1.35]}]}}

# the simulator's camera looking along world +x, level: camera x right = world -y, y down = world -z, z forward = world +x
R_CAM_WORLD = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]])

# the size of make_frame_arrays' frames, pixels
W, H = 64, 48


# the shipped OOI model (it always ships: package data)
SHIPPED_MODEL = STATIC_DIR / "models" / "ooi.onnx"


def synthetic_frames(name: str, indices=None, *, start: int = 0, n: int | None = None, **options) -> list:
    """Frames of the shipped scene `name`: at `indices` (each seeked to), or else `n` consecutive frames from
    `start`. options go to open_source (width, height, sensor, scene overrides...)."""
    from hpt4m.sources import open_source

    with open_source(f"synthetic:{name}", **options) as src:
        if indices is None:
            if n is None:
                raise ValueError("synthetic_frames: give the frame indices or n")
            src.seek(start)
            return [src.read() for _ in range(n)]
        out = []
        for i in indices:
            src.seek(i)
            out.append(src.read())
        return out


def make_frame_arrays(i: int) -> tuple[np.ndarray, np.ndarray]:
    """Known (H, W, 3) uint8 RGB (red is 10 * i, green the column, blue 200) and (H, W) float32 depth metres (a ramp
    of 1 cm a column plus i mm, with a 5 x 5 hole at the top left) of frame i."""
    color = np.zeros((H, W, 3), np.uint8)
    color[..., 0] = (10 * i) % 256
    color[..., 1] = np.arange(W, dtype=np.uint8)[None, :]
    color[..., 2] = 200
    depth = (1.0 + 0.01 * np.arange(W, dtype=np.float32)[None, :] + 0.001 * i) * np.ones((H, 1), np.float32)
    depth[:5, :5] = 0.0
    return color, depth.astype(np.float32)


def write_tum(folder: Path, n: int = 4) -> Path:
    """A TUM RGB-D folder of n make_frame_arrays frames at 30 fps (depth 4 ms after colour, 5000 units a metre)."""
    import cv2

    (folder / "rgb").mkdir(parents=True)
    (folder / "depth").mkdir()
    rgb, dep = ["# color images", "# timestamp filename"], ["# depth maps"]
    for i in range(n):
        c, d = make_frame_arrays(i)
        t = 1305031102.0 + i / 30
        cv2.imwrite(str(folder / f"rgb/{t:.6f}.png"), cv2.cvtColor(c, cv2.COLOR_RGB2BGR))
        cv2.imwrite(str(folder / f"depth/{t + 0.004:.6f}.png"), np.rint(d * 5000).astype(np.uint16))
        rgb.append(f"{t:.6f} rgb/{t:.6f}.png")
        dep.append(f"{t + 0.004:.6f} depth/{t + 0.004:.6f}.png")
    (folder / "rgb.txt").write_text("\n".join(rgb) + "\n")
    (folder / "depth.txt").write_text("\n".join(dep) + "\n")
    (folder / "intrinsics.yaml").write_text("fx: 50.0\nfy: 51.0\ncx: 31.5\ncy: 23.5\n")
    return folder


def write_image_folder(folder: Path, n: int = 3, *, color_ext: str = "png") -> Path:
    """An image folder (color/NNNN.<color_ext>, depth/NNNN.png in millimetres) of n make_frame_arrays frames."""
    import cv2

    (folder / "color").mkdir(parents=True, exist_ok=True)
    (folder / "depth").mkdir(exist_ok=True)
    for i in range(n):
        c, d = make_frame_arrays(i)
        cv2.imwrite(str(folder / f"color/{i:04d}.{color_ext}"), cv2.cvtColor(c, cv2.COLOR_RGB2BGR))
        cv2.imwrite(str(folder / f"depth/{i:04d}.png"), np.rint(d * 1000).astype(np.uint16))
    return folder


def wait_for_lines(path: Path, n: int, timeout: float = 60.0) -> bool:
    """Wait until the text file `path` (a recorder's index.jsonl, say) holds at least n lines; False on timeout."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if path.exists() and path.read_text().count("\n") >= n:
            return True
        time.sleep(0.05)
    return False


def csv_rows(path: Path) -> list[dict]:
    """The rows of a CSV file with a header line, as dicts of strings."""
    return list(csv.DictReader(io.StringIO(Path(path).read_text())))


def make_roi(box, *, level: float = 100.0, n_voxels: int = 10):
    """An ROI over `box` (u0, v0, u1, v1) whose mask is the whole box (empty for a degenerate box), cut at `level` %."""
    from hpt4m.types import ROI

    u0, v0, u1, v1 = box
    return ROI(box, np.ones((max(v1 - v0, 0), max(u1 - u0, 0)), dtype=bool), np.zeros(3), 1.0, n_voxels, level)


def stop_serve(proc, timeout: float = 60.0) -> str:
    """Ctrl-C a `serve` subprocess (stdout piped, text) and return the rest of its output. One that has not stopped
    within `timeout` s is asked for every thread's stack (serve's SIGUSR1 faulthandler), killed, and the test fails
    with that output: where it hung."""
    import signal
    import subprocess
    import time

    import pytest

    proc.send_signal(signal.SIGINT)
    try:
        return proc.communicate(timeout=timeout)[0]
    except subprocess.TimeoutExpired:
        proc.send_signal(signal.SIGUSR1)
        time.sleep(2.0)
        proc.kill()
        out = proc.communicate()[0]  # closes the pipes: no ResourceWarning for a later test
        pytest.fail(f"serve did not stop within {timeout:g} s of Ctrl-C; its output, then its threads:\n"
                    + out[-12000:])
