"""Shared OOI fixtures: a tiny model trained once per session through the real `hpt4m train-ooi` verb."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.helpers import SHIPPED_MODEL


@pytest.fixture(scope="session")
def tiny_model(tmp_path_factory) -> Path:
    """A model from a few training steps (2 object + 1 scene crop per class, last block tuned 2 epochs): real training and export."""
    from hpt4m_app.cli import main

    out = tmp_path_factory.mktemp("ooi_model") / "tiny.onnx"
    rc = main(["train-ooi", "--synthetic", "2", "--scene-per-class", "1", "--tune-epochs", "2", "--seed", "1", "--input-size", "160",
               "--out", str(out), "--debug-dir", ""])
    assert rc == 0
    return out


@pytest.fixture(scope="session")
def any_model() -> Path:
    """The shipped model (it always ships; the same network as the tiny one): no training run needed."""
    return SHIPPED_MODEL
