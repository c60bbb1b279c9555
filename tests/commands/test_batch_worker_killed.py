"""Fault matrix: a Ray worker killed mid-`batch` (the OOM killer, an operator). That trial is retried once, then
reported failed; the other trial finishes; a second `batch` run skips the finished one and runs the failed one."""

from __future__ import annotations

import json
import os
import signal
import threading
import time

import psutil
import pytest


def _trial_workers() -> list[psutil.Process]:
    """Ray worker processes running a trial now (Ray titles a busy worker `ray::run_trial`); not the trial's own
    tracker process, a child that inherits the title."""
    def titled(p: psutil.Process) -> bool:
        return any("ray::run_trial" in c for c in (p.cmdline() or []))

    out = []
    for p in psutil.process_iter():
        try:
            if titled(p) and not (p.parent() is not None and titled(p.parent())):
                out.append(p)
        except (psutil.NoSuchProcess, psutil.AccessDenied, psutil.ZombieProcess):
            continue
    return out


def _runs(p: psutil.Process, name: str) -> bool:
    """The worker runs trial `name`: it holds that trial's process.log open (run_trial's temporary run folder)."""
    try:
        return any(f.path.endswith(f"/{name}/process.log") for f in p.open_files())
    except (psutil.NoSuchProcess, psutil.AccessDenied, psutil.ZombieProcess):
        return False


def _killer(kills: list[int], n: int, name: str, stop: threading.Event) -> None:
    """SIGKILL the first `n` distinct workers seen running trial `name`, each once it has run a second."""
    seen: dict[int, float] = {}
    while not stop.is_set() and len(kills) < n:
        now = time.monotonic()
        for p in _trial_workers():
            if not _runs(p, name):
                continue
            seen.setdefault(p.pid, now)
            if p.pid not in kills and now - seen[p.pid] > 1.0:
                os.kill(p.pid, signal.SIGKILL)
                kills.append(p.pid)
        time.sleep(0.1)


@pytest.mark.slow
@pytest.mark.timeout(900)
def test_a_killed_worker_is_retried_once_then_its_trial_fails_and_a_rerun_resumes(tmp_path, capsys):
    from hpt4m_app.cli import main

    out = tmp_path / "out"
    # one worker: the trials run one after the other; two-balls' worker is killed, and its retry's too
    trials = ["synthetic:two-balls", "synthetic:yaw-sweep"]
    kills: list[int] = []
    stop = threading.Event()
    killer = threading.Thread(target=_killer, args=(kills, 2, "two-balls", stop), daemon=True)
    killer.start()
    try:
        rc = main(["batch", *trials, "--out", str(out), "--workers", "1", "--frames", "60", "--pose", "truth"])
    finally:
        stop.set()
        killer.join(10)
    assert len(kills) == 2  # the first run and its one retry
    assert rc == 1
    err = capsys.readouterr().err
    assert "trial two-balls failed: its worker died twice (retried once)" in err
    bad = json.loads((out / "two-balls" / "batch.json").read_text())
    assert bad["status"] == "failed"
    good = json.loads((out / "yaw-sweep" / "batch.json").read_text())
    assert good["status"] == "ok" and (out / "yaw-sweep" / "report.html").is_file()
    # the second run: yaw-sweep is finished and skipped, two-balls runs again and succeeds
    assert main(["batch", *trials, "--out", str(out), "--workers", "1", "--frames", "60", "--pose", "truth"]) == 0
    assert "1 skipped" in capsys.readouterr().out
    assert json.loads((out / "two-balls" / "batch.json").read_text())["status"] == "ok"
