"""End to end: a short face scene through `hpt4m process` with the face tracker and the tracked pose driving the map."""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import numpy as np

from tests.paths import REPO


def test_face_scene_through_process(tmp_path):
    (tmp_path / "c.yaml").write_text("tracker:\n  kind: face\nthermal:\n  pose: tracked\n")
    r = subprocess.run([sys.executable, "-m", "hpt4m_app.cli", "--config", str(tmp_path / "c.yaml"), "process",
                        "synthetic:face-turn-360", "--out", str(tmp_path / "o"), "--frames", "12"],
                       capture_output=True, text=True, cwd=REPO)
    assert r.returncode == 0, r.stderr
    out = tmp_path / "o"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["frames"] == 12 and summary["pose_rate"] == 1.0  # the subject faces the camera at the start
    with (out / "frames.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 12 and all(row["tracked"] == "1" for row in rows)
    assert summary["voxels"] > 0
    # the subject stands 1.3 m in front of the camera (scene: camera x 0.6, subject x 1.9), head at the image centre
    z = np.array([float(row["z"]) for row in rows])
    x = np.array([float(row["x"]) for row in rows])
    assert np.all(np.abs(z - 1.3) < 0.05) and np.all(np.abs(x) < 0.05)
    assert all(float(row["confidence"]) > 0.5 for row in rows)
