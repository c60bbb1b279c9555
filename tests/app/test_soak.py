"""The soak (hpt4m_app.soak, scripts/soak.py) for 3 minutes: memory, threads and descriptors stay flat, the engine
does not slow down, and the JSON and plot are written. The 60-minute figures are in docs/hardening.md."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from .conftest import make_config

pytestmark = pytest.mark.slow


@pytest.mark.timeout(900)
def test_three_minute_soak_is_flat(tmp_path):
    rec = tmp_path / "recording"
    subprocess.run([sys.executable, "-m", "hpt4m_app.cli", "record", "synthetic:search-room", "--out", str(rec),
                    "--frames", "300"], check=True, capture_output=True)
    from hpt4m_app.soak import soak, write

    # the tracked pose, as a lab runs it: the tracker's process is part of what must not grow
    report = soak(make_config(tmp_path, {"thermal": {"pose": "tracked"}}), str(rec), minutes=3.0, sample_every_s=5.0, change_every_s=30.0, warmup_min=1.0)
    js, png = write(report, tmp_path / "soak")
    data = json.loads(js.read_text())
    tr = data["trends"]
    assert png.stat().st_size > 10_000 and tr["samples"] >= 20
    assert report.client_error == ""
    assert len(report.actions) >= 5 and all("seek to frame" in a for a in report.actions)
    # generous bounds: the hour-long target is 50 MB after the first 5 minutes
    assert tr["memory_growth_mb_fit"] < 80, tr
    assert tr["threads_min_max"][1] - tr["threads_min_max"][0] <= 4, tr
    assert tr["fds_min_max"][1] - tr["fds_min_max"][0] <= 6, tr
    # the engine does not slow down: the last third of the windows against the first (seek windows left out)
    steady = [s["engine_fps"] for s in data["samples"] if s["t_s"] >= 60 and not s["seek_in_window"]]
    third = max(1, len(steady) // 3)
    first, last = sum(steady[:third]) / third, sum(steady[-third:]) / third
    assert last >= 0.6 * first, (first, last)
    assert tr["warm_voxels_min_max"][1] > 0 and tr["instances_max"] >= 1  # the engine did its work
