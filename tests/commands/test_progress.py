"""The verbs' progress (hpt4m_app.commands.progress): plain lines, never a carriage return, where stderr is not a
terminal, with a line per `every` items and a last one with the final count; and process and bench through a real
pipe."""

from __future__ import annotations

import io
import re
import subprocess
import sys

from hpt4m_app.commands.progress import Progress

from tests.helpers import REPO


def _counts(text: str, verb: str) -> list[int]:
    return [int(n) for n in re.findall(rf"^{verb} (\d+)(?:/\d+)? frames  \d+\.\d fps$", text, re.M)]


def test_plain_lines_every_n_frames_and_the_final_count():
    out = io.StringIO()  # not a terminal
    with Progress(25, desc="process", verb="processed", stream=out, every=10) as p:
        for _ in range(25):
            p.update()
    text = out.getvalue()
    assert "\r" not in text
    assert _counts(text, "processed") == [10, 20, 25]
    assert text.splitlines()[0].startswith("processed 10/25 frames  ")


def test_default_every_gives_about_ten_lines_and_no_total_a_line_per_hundred():
    out = io.StringIO()
    with Progress(60, desc="x", verb="read", stream=out) as p:
        for _ in range(60):
            p.update()
    assert _counts(out.getvalue(), "read") == list(range(6, 61, 6))
    out = io.StringIO()
    with Progress(None, desc="record", verb="recorded", stream=out) as p:  # a live camera: no total
        for _ in range(250):
            p.update()
        p.write("skipped frame 7: bad PNG")
    lines = out.getvalue().splitlines()
    assert _counts(out.getvalue(), "recorded") == [100, 200, 250]
    assert "skipped frame 7: bad PNG" in lines and lines[-1].startswith("recorded 250 frames  ")


def test_a_terminal_gets_the_tqdm_bar():
    out = io.StringIO()
    with Progress(5, desc="process", verb="processed", stream=out, bar=True) as p:
        for _ in range(5):
            p.update()
    assert "\r" in out.getvalue() and "process" in out.getvalue() and _counts(out.getvalue(), "processed") == []


def _stderr(args: list[str]) -> str:
    r = subprocess.run([sys.executable, "-m", "hpt4m_app.cli", *args], cwd=REPO, capture_output=True, timeout=300)
    err = r.stderr.decode()  # bytes: text mode would turn each carriage return into a newline
    assert r.returncode == 0, err
    return err


def test_process_through_a_pipe_writes_a_line_per_two_frames(tmp_path):
    err = _stderr(["process", "synthetic:two-balls", "--frames", "20", "--pose", "truth",
                   "--out", str(tmp_path / "out")])
    assert "\r" not in err
    assert _counts(err, "processed") == list(range(2, 21, 2)), err  # 20 frames: a line per 2, the last at 20


def test_bench_through_a_pipe_writes_plain_lines(tmp_path):
    err = _stderr(["bench", "synthetic:two-balls", "--frames", "10", "--pose", "truth",
                   "--warmup", "0"])
    assert "\r" not in err
    assert _counts(err, "read") == list(range(1, 11)) and _counts(err, "timed") == list(range(1, 11)), err
