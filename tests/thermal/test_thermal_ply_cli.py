"""The process / bench verbs on a short synthetic run (the PLY round trip is in tests/export)."""

import json
import subprocess
import sys

from hpt4m.export.ply import read_ply


def test_process_and_bench_verbs(tmp_path):
    src = "synthetic:two-balls"
    opts = ["--config", str(tmp_path / "c.yaml")]
    (tmp_path / "c.yaml").write_text("thermal:\n  pose: truth\n")
    r = subprocess.run([sys.executable, "-m", "hpt4m_app.cli", *opts, "process", src, "--out", str(tmp_path / "o"), "--frames", "8"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    out = tmp_path / "o"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["frames"] == 8 and summary["pose_rate"] == 1.0
    lines = (out / "frames.csv").read_text().splitlines()
    assert len(lines) == 9 and lines[0].startswith("index,timestamp,tracked")
    pts, col, heat = read_ply(out / "thermal.ply")
    assert len(pts) == summary["voxels"] > 0 and heat.max() > 0
    r = subprocess.run([sys.executable, "-m", "hpt4m_app.cli", *opts, "bench", src, "--frames", "4", "--warmup", "1",
                        "--json", str(tmp_path / "b.json")], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    b = json.loads((tmp_path / "b.json").read_text())
    assert b["frames"] == 4 and b["stages_ms"]["thermal"]["median"] > 0 and b["pipeline_fps"] > 0
