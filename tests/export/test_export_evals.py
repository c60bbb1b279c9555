"""`eval search` writes its instance table and events through the exporters' writers: they read back equal to
the table and events in its JSON."""

from __future__ import annotations

import csv
import io
import json

from hpt4m_app.cli import main
from hpt4m.ooi.instance_map import TABLE_COLUMNS


def test_eval_search_tables_read_back_as_its_json(tmp_path, capsys):
    out = tmp_path / "es.json"
    assert main(["eval", "search", "synthetic:clustered", "--frames", "35", "--pose", "truth", "--json", str(out)]) == 0, \
        capsys.readouterr().err
    metrics = json.loads(out.read_text())
    rows = list(csv.DictReader(io.StringIO((tmp_path / "es.instances.csv").read_text())))
    assert rows and list(rows[0]) == list(TABLE_COLUMNS)  # the red ball, found by frame 35
    assert rows == [{k: "" if v is None else str(v) for k, v in r.items()} for r in metrics["table"]]
    events = [json.loads(line) for line in (tmp_path / "es.events.jsonl").read_text().splitlines()]
    assert events == metrics["events"]
    assert (tmp_path / "es.config.yaml").exists()
