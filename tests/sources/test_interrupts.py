"""Ctrl-C during `hpt4m record`, and a machine without the OpenNI2 library."""

from __future__ import annotations

import os
import signal
import subprocess
import sys

import numpy as np

from hpt4m.sources import open_source

from tests.helpers import REPO, make_frame_arrays, wait_for_lines, write_tum


def test_ctrl_c_closes_the_recording_cleanly(tmp_path):
    big = write_tum(tmp_path / "big", n=300)
    out = tmp_path / "rec"
    p = subprocess.Popen([sys.executable, "-m", "hpt4m_app.cli", "record", str(big), "--out", str(out)],
                         cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    wait_for_lines(out / "index.jsonl", 5)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 0, err
    assert "interrupted: the recording is closed with" in err
    src = open_source(out)
    got = list(src)
    assert 5 <= len(got) == src.frame_count < 300 and not src.skipped
    assert np.array_equal(got[-1].color, make_frame_arrays(got[-1].index)[0])


def test_missing_openni2_library_names_the_package(tmp_path):
    # The library is installed here, so the search path is pointed at an empty folder to see what a
    # machine without libopenni2-0 gets: one clear error with the install command, no traceback.
    code = (
        "import sys\n"
        "from pathlib import Path\n"
        "import hpt4m.sources.openni2 as o\n"
        f"o._candidate_dirs = lambda: [Path({str(tmp_path)!r})]\n"
        "from hpt4m_app.cli import main\n"
        "sys.exit(main(['info', 'openni2:Dummy']))\n"
    )
    env = dict(os.environ, XDG_CACHE_HOME=str(tmp_path / "cache"))
    r = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=60, env=env)
    assert r.returncode == 2, r.stderr
    assert "OpenNI2 library" in r.stderr and "apt-get install libopenni2-0" in r.stderr
    assert "Traceback" not in r.stderr
