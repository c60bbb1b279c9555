"""The thermal PLY round trip and the process / bench verbs on a short synthetic run."""

import json
import subprocess
import sys

import numpy as np

from hpt4m.thermal import read_thermal_ply, write_thermal_ply


def test_ply_round_trip(tmp_path):
    rng = np.random.default_rng(3)
    p = rng.normal(size=(50, 3)).astype(np.float32)
    c = rng.integers(0, 256, (50, 3)).astype(np.uint8)
    h = rng.uniform(0, 1, 50).astype(np.float32)
    write_thermal_ply(tmp_path / "t.ply", p, c, h)
    p2, c2, h2 = read_thermal_ply(tmp_path / "t.ply")
    assert np.array_equal(p, p2) and np.array_equal(c, c2) and np.array_equal(h, h2)
    assert (tmp_path / "t.ply").read_bytes().startswith(b"ply\nformat binary_little_endian 1.0\n")


def test_process_and_bench_verbs(tmp_path):
    src = "synthetic:two-balls"
    opts = ["--config", str(tmp_path / "c.yaml")]
    (tmp_path / "c.yaml").write_text("thermal:\n  pose: truth\n")
    r = subprocess.run([sys.executable, "-m", "app.cli", *opts, "process", src, "--out", str(tmp_path / "o"), "--frames", "8"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    out = tmp_path / "o"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["frames"] == 8 and summary["pose_rate"] == 1.0
    lines = (out / "frames.csv").read_text().splitlines()
    assert len(lines) == 9 and lines[0].startswith("index,timestamp,tracked")
    pts, col, heat = read_thermal_ply(out / "thermal.ply")
    assert len(pts) == summary["voxels"] > 0 and heat.max() > 0
    r = subprocess.run([sys.executable, "-m", "app.cli", *opts, "bench", src, "--frames", "4", "--warmup", "1",
                        "--json", str(tmp_path / "b.json")], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    b = json.loads((tmp_path / "b.json").read_text())
    assert b["frames"] == 4 and b["stages_ms"]["thermal"]["median"] > 0 and b["pipeline_fps"] > 0
