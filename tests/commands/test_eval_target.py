"""`hpt4m eval target`: the table and the JSON on a simulated source, one clear line for a source without truth."""

from __future__ import annotations

import json

from hpt4m_app.cli import main
from tests.helpers import write_tum


def test_table_and_json(tmp_path, capsys):
    out = tmp_path / "target.json"
    assert main(["eval", "target", "synthetic:two-balls", "--frames", "20", "--pose", "truth", "--json", str(out)]) == 0
    res = json.loads(out.read_text())
    assert set(res["pose"]) == {"truth"} and res["tracker"] == "helmet" and res["source_frames"] == 20
    printed = capsys.readouterr().out
    assert "gaze_hit" in printed and "0.307 m, 19.8 deg" in printed
    s = res["pose"]["truth"]["gaze_hit"]
    assert f"{s['frames']:10d}" in printed


def test_a_source_without_truth_is_one_clear_error(tmp_path, capsys):
    tum = write_tum(tmp_path / "tum")
    assert main(["eval", "target", str(tum), "--json", str(tmp_path / "t.json")]) != 0
    err = capsys.readouterr().err
    assert "eval target needs ground truth" in err and "Traceback" not in err
    assert not (tmp_path / "t.json").exists()
