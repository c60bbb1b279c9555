"""`hpt4m batch` on a real local Ray: two short trials and an unreadable recording, the merged table, the index page,
resuming, and --force."""

from __future__ import annotations

import json

import pytest

pytest.importorskip("ray")

from tests.helpers import csv_rows  # noqa: E402


@pytest.mark.slow  # starts a local Ray: ~21 s; the default suite keeps to its 10 minutes
def test_batch_on_local_ray_with_one_bad_recording(tmp_path, capsys):
    from hpt4m_app.cli import main

    bad = tmp_path / "broken.oni"
    bad.write_bytes(b"not an oni file" * 100)
    out = tmp_path / "out"
    trials = ["synthetic:two-balls", "synthetic:yaw-sweep", str(bad)]
    rc = main(["batch", *trials, "--out", str(out), "--workers", "2", "--frames", "8", "--pose", "truth"])
    assert rc == 1  # one trial failed; the others went on
    err = capsys.readouterr().err
    assert "trial broken failed" in err and str(bad) in err and "hpt4m-batch-" not in err

    for name in ("two-balls", "yaw-sweep"):
        st = json.loads((out / name / "batch.json").read_text())
        assert st["status"] == "ok" and (out / name / "report.html").is_file() and (out / name / "attention.csv").is_file()
    bad_st = json.loads((out / "broken" / "batch.json").read_text())
    assert bad_st["status"] == "failed" and "not an OpenNI2 recording" in bad_st["error"]

    rows = csv_rows(out / "trials.csv")
    by_trial = {r["trial"]: r for r in rows}
    assert set(by_trial) == {"two-balls", "yaw-sweep", "broken"}
    assert by_trial["broken"]["status"] == "failed" and by_trial["two-balls"]["frames"] == "8"
    index = (out / "index.html").read_text()
    assert 'href="two-balls/report.html"' in index and 'href="yaw-sweep/report.html"' in index
    assert 'href="broken/report.html"' not in index and "not an OpenNI2 recording" in index

    # resumed: the finished trials are skipped (Ray is not even started), the failed one is tried again
    before = (out / "two-balls" / "report.html").stat().st_mtime_ns
    assert main(["batch", *trials[:2], "--out", str(out)]) == 0
    assert "2 skipped" in capsys.readouterr().out
    assert (out / "two-balls" / "report.html").stat().st_mtime_ns == before
    summary = json.loads((out / "batch_summary.json").read_text())
    assert summary["run"] == 0 and summary["per_trial"]["two-balls"]["status"] == "skipped"

    # --force runs them again (here one after another, without Ray)
    assert main(["batch", trials[0], "--out", str(out), "--force", "--sequential", "--frames", "4", "--pose", "truth"]) == 0
    assert (out / "two-balls" / "report.html").stat().st_mtime_ns != before
    assert csv_rows(out / "trials.csv")[0]["frames"] == "4"


@pytest.mark.slow
def test_batch_on_an_existing_cluster(tmp_path, capsys):
    """--address: a Ray cluster started by another process (its head lives as long as that process does)."""
    import subprocess
    import sys

    from hpt4m_app.cli import main

    head = subprocess.Popen(
        [sys.executable, "-c", "import ray, sys, time; ray.init(num_cpus=1, include_dashboard=False, "
         "_node_ip_address='127.0.0.1'); "
         "print(ray.get_runtime_context().gcs_address, flush=True); sys.stdin.read()"],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        address = head.stdout.readline().strip()
        assert ":" in address
        out = tmp_path / "out"
        assert main(["batch", "synthetic:two-balls", "--out", str(out), "--address", address, "--frames", "4",
                     "--pose", "truth", "--cpus-per-trial", "1"]) == 0  # the head has 1 CPU
        assert f"on Ray {address}" in capsys.readouterr().out
        assert json.loads((out / "two-balls" / "batch.json").read_text())["status"] == "ok"
        assert (out / "two-balls" / "report.html").is_file()
    finally:
        head.stdin.close()  # the head process ends, and its cluster with it
        head.wait(timeout=60)
        head.stdout.close()
