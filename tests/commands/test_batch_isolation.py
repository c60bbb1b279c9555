"""A bug in one trial (any exception, not only an HPT4MError) fails that trial alone: the batch goes on, reports
it failed with the exception's type, keeps its traceback in the trial's process.log, and exits 1."""

from __future__ import annotations

import json

import pytest

from hpt4m.sources import SCHEMES
from tests.helpers import csv_rows


def _buggy_source(rest, **options):
    return {}["a reader with a bug: " + rest]  # a KeyError, as a reader's unchecked field would raise


@pytest.fixture
def buggy_scheme():
    SCHEMES.register("buggy", _buggy_source)
    try:
        yield
    finally:
        SCHEMES.unregister("buggy")


def test_a_trial_that_raises_a_bug_fails_alone(tmp_path, capsys, buggy_scheme):
    from hpt4m_app.cli import main

    out = tmp_path / "out"
    trials = ["buggy:first", "synthetic:two-balls"]  # the bug comes first: the batch must go on past it
    rc = main(["batch", *trials, "--out", str(out), "--sequential", "--frames", "4", "--pose", "truth"])
    assert rc == 1
    err = capsys.readouterr().err
    assert "trial buggy_first failed: KeyError" in err
    bad = json.loads((out / "buggy_first" / "batch.json").read_text())
    assert bad["status"] == "failed" and bad["error"].startswith("KeyError:")
    assert "Traceback" in (out / "buggy_first" / "process.log").read_text()
    good = json.loads((out / "two-balls" / "batch.json").read_text())
    assert good["status"] == "ok" and (out / "two-balls" / "report.html").is_file()
    rows = {r["trial"]: r for r in csv_rows(out / "trials.csv")}
    assert rows["buggy_first"]["status"] == "failed" and rows["two-balls"]["frames"] == "4"
