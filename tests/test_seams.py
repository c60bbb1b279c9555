"""The three seams together: a tracker, an occlusion strategy and an exporter defined here, in tests/ alone
(no file in hpt4m/ or app/ names them), chosen by a config file and run through `hpt4m process`."""

from __future__ import annotations

import csv
import dataclasses
import json

import numpy as np
import pytest

from hpt4m_app.cli import main
from hpt4m.config import param
from hpt4m.export import Exporter, register_exporter
from hpt4m.thermal.occlusion import OcclusionStrategy, register_occlusion, unregister_occlusion
from hpt4m.tracking import register_tracker, unregister_tracker
from hpt4m.types import HeadPose, TrackResult


@dataclasses.dataclass
class SeamToyConfig:
    confidence: float = param(0.25, "The confidence the toy reports.", min=0.0, max=1.0)


@dataclasses.dataclass
class SeamToyDetail:
    def status_lines(self) -> list[str]:
        return ["seam toy: the simulator's truth"]

    def draw(self, image):
        return image


class SeamToyTracker:
    """Reports the simulator's true head pose, with a recognisable support count and the configured confidence."""

    SUPPORT = 7

    def __init__(self, tracker_cfg) -> None:
        self.confidence = tracker_cfg.section("seam-toy").confidence

    def update(self, frame) -> TrackResult:
        pose = HeadPose(frame.truth.T_camera_head.copy(), self.confidence, self.SUPPORT, frame.timestamp)
        return TrackResult(pose=pose, detail=SeamToyDetail())

    def reset(self) -> None:
        pass


class SeamXRay(OcclusionStrategy):
    """Everything in the envelope is visible (x-ray heat); counts the candidates it was asked about."""

    asked = 0

    def __init__(self, cfg, camera) -> None:
        pass

    def visible(self, sample, sight):
        SeamXRay.asked += len(sight.voxels)
        return np.ones(len(sight.voxels), dtype=bool)


class SeamLogExporter(Exporter):
    """One line per frame: index, the pose's support and the number of warm voxels."""

    name = "seam-log"

    def __init__(self, ctx) -> None:
        super().__init__(ctx)
        self.rows: list[str] = []

    def write(self, result) -> None:
        support = result.pose.support if result.pose is not None else -1
        self.rows.append(f"{result.frame.index} {support} {len(result.voxel_heat)}")

    def close(self, summary: dict) -> list[str]:
        rel = self.ctx.file_name("seam.txt")
        (self.ctx.out_dir / rel).write_text("\n".join(self.rows) + "\n")
        return [rel]


@pytest.fixture
def seams():
    register_tracker("seam-toy", SeamToyTracker, SeamToyConfig)
    register_occlusion("seam-xray", SeamXRay)
    register_exporter(SeamLogExporter)
    SeamXRay.asked = 0
    yield
    unregister_occlusion("seam-xray")
    unregister_tracker("seam-toy")


def test_toy_tracker_occlusion_and_exporter_run_through_process(seams, tmp_path):
    cfg = tmp_path / "toys.yaml"
    cfg.write_text("tracker:\n  kind: seam-toy\n  seam-toy:\n    confidence: 0.5\nthermal:\n  occlusion: seam-xray\n"
                   "ooi:\n  stage: false\n")
    out = tmp_path / "run"
    assert main(["--config", str(cfg), "process", "synthetic:two-balls", "--out", str(out), "--frames", "30",
                 "--export", "seam-log"]) == 0
    rows = [line.split() for line in (out / "seam.txt").read_text().splitlines()]
    assert [int(r[0]) for r in rows] == list(range(30))
    assert all(int(r[1]) == SeamToyTracker.SUPPORT for r in rows)  # the toy tracker drove every frame
    assert int(rows[-1][2]) > 0  # and heated the map
    assert SeamXRay.asked > 0  # through the toy occlusion strategy
    with open(out / "frames.csv") as fh:
        confidences = {float(r["confidence"]) for r in csv.DictReader(fh)}
    assert confidences == {0.5}  # the toy's own config section, from the user's file
    summary = json.loads((out / "summary.json").read_text())
    assert "seam.txt" in summary["files"] and summary["frames"] == 30
