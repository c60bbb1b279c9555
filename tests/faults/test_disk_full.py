"""Fault matrix: the disk fills up during `record` and during `process` (a small tmpfs mounted by the test; the
suite runs as root). The user gets one error line naming the path, no traceback, a non-zero exit, and everything
up to the last whole frame stays readable."""

from __future__ import annotations

import csv
import io
import subprocess
import sys

import numpy as np
import pytest

from hpt4m.sources import open_source
from tests.fuzz import builders
from tests.helpers import make_frame_arrays
from tests.paths import REPO


@pytest.fixture
def small_disk(tmp_path, request):
    """A tmpfs of 160 KiB (or the KiB an indirect parameter gives) at tmp_path/disk; a small file takes 4 KiB of it."""
    mnt = tmp_path / "disk"
    mnt.mkdir()
    size = f"size={getattr(request, 'param', 160)}k"
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", size, "tmpfs", str(mnt)], capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here (needs root or CAP_SYS_ADMIN): {r.stderr.strip()}")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", "-l", str(mnt)], check=False)


def cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "hpt4m_app.cli", *args], cwd=REPO, capture_output=True, text=True,
                          timeout=300)


def test_record_on_a_full_disk_says_where_and_keeps_every_whole_frame(tmp_path, small_disk):
    src = builders.write_recording(tmp_path / "src", n=60)
    out = small_disk / "rec"
    r = cli("record", str(src), "--out", str(out))
    assert r.returncode != 0, r.stderr
    assert "Traceback" not in r.stderr, r.stderr
    err = [line for line in r.stderr.splitlines() if line.startswith("hpt4m record: error:")]
    assert len(err) == 1 and str(out) in err[0] and "No space left on device" in err[0], r.stderr
    with open_source(out) as rec:
        frames = list(rec)
    assert 0 < len(frames) < 60 and rec.skipped == []
    assert f"the recording holds the {len(frames)} frames before it" in err[0]
    for f in frames:  # each whole frame is the source's, pixel for pixel
        c, d = make_frame_arrays(f.index)
        assert np.array_equal(f.color, c) and np.allclose(f.depth, d, atol=5e-4)


@pytest.mark.parametrize("small_disk", [64], indirect=True)
def test_process_on_a_full_disk_says_where_and_keeps_the_frames_table(tmp_path, small_disk):
    """The run's per-frame table is written as it goes; the thermal cloud at the end no longer fits."""
    src = builders.write_recording(tmp_path / "src", n=60)
    out = small_disk / "out"
    r = cli("process", str(src), "--out", str(out))
    assert r.returncode != 0, r.stderr
    assert "Traceback" not in r.stderr, r.stderr
    err = [line for line in r.stderr.splitlines() if line.startswith("hpt4m process: error:")]
    assert len(err) == 1 and str(out) in err[0] and "No space left on device" in err[0], r.stderr
    text = (out / "frames.csv").read_text()
    whole = text[: text.rfind("\n") + 1]  # up to the last whole line
    rows = list(csv.DictReader(io.StringIO(whole)))
    assert rows and [int(row["index"]) for row in rows] == list(range(len(rows)))
    assert all(None not in row.values() for row in rows)  # every whole row has every column
