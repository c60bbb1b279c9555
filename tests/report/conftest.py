"""One real `hpt4m process --report --mcap --video` run of the search room's first bottle (8 s), shared by the report tests."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def search_run(tmp_path_factory):
    from hpt4m_app.cli import main

    out = tmp_path_factory.mktemp("search-room") / "run"
    assert main(["process", "synthetic:search-room", "--out", str(out), "--frames", "240", "--pose", "truth",
                 "--report", "--crops-every", "0", "--mcap", str(out / "trial.mcap"), "--video", str(out / "trial.mp4")]) == 0
    return out
