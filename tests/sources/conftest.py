"""Fixtures shared by the frame-source tests: small real files made in the test."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from tests.paths import REAL

W, H = 64, 48


def make_frame_arrays(i: int) -> tuple[np.ndarray, np.ndarray]:
    """Known colour (RGB, value depends on i) and depth (metres, a ramp plus i mm, with a hole)."""
    color = np.zeros((H, W, 3), np.uint8)
    color[..., 0] = (10 * i) % 256
    color[..., 1] = np.arange(W, dtype=np.uint8)[None, :]
    color[..., 2] = 200
    depth = (1.0 + 0.01 * np.arange(W, dtype=np.float32)[None, :] + 0.001 * i) * np.ones((H, 1), np.float32)
    depth[:5, :5] = 0.0
    return color, depth.astype(np.float32)


def write_tum(folder: Path, n: int = 4) -> Path:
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


@pytest.fixture
def tum_dir(tmp_path) -> Path:
    return write_tum(tmp_path / "tum")


@pytest.fixture
def real() -> Path:
    if not REAL.is_dir():
        pytest.skip("shared real samples (../shared/data/real) are absent")
    return REAL
