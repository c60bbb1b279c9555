"""Fixtures shared by the frame-source tests: small real files made in the test (builders in tests.helpers)."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.helpers import H, W, make_frame_arrays, write_tum  # noqa: F401  (tests/app imports write_tum from here)
from tests.paths import REAL


@pytest.fixture
def tum_dir(tmp_path) -> Path:
    return write_tum(tmp_path / "tum")


@pytest.fixture
def real() -> Path:
    if not REAL.is_dir():
        pytest.skip("shared real samples (../shared/data/real) are absent")
    return REAL
