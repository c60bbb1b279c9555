"""The valid inputs the fuzz tests start from, built once per test run in a temporary folder (removed at exit)."""

from __future__ import annotations

import atexit
import functools
import shutil
import tempfile
from pathlib import Path

from tests.fuzz import builders


@functools.lru_cache(maxsize=None)
def _root() -> Path:
    root = Path(tempfile.mkdtemp(prefix="hpt4m-fuzz-bases-"))
    atexit.register(shutil.rmtree, root, ignore_errors=True)
    return root


@functools.lru_cache(maxsize=None)
def image_folder() -> Path:
    return builders.write_image_folder(_root() / "images", n=3)


@functools.lru_cache(maxsize=None)
def tum() -> Path:
    return builders.write_tum(_root() / "tum", n=3)


@functools.lru_cache(maxsize=None)
def recording() -> Path:
    return builders.write_recording(_root() / "recording", n=3)


@functools.lru_cache(maxsize=None)
def oni(codec: str) -> bytes:
    return builders.write_oni(_root() / f"valid_{codec}.oni", n=3, depth_codec=codec).read_bytes()


@functools.lru_cache(maxsize=None)
def bag(ros1: bool) -> Path:
    ts = builders.ros2_typestore()
    pairs = [builders.valid_image_pair(ts, i) for i in range(3)]
    return builders.write_bag(_root() / ("valid.bag" if ros1 else "valid_ros2"), pairs, ros1=ros1)
