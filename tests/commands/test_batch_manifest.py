"""`hpt4m batch --manifest`: the manifest's columns carried into trials.csv and trials.parquet, a row naming a missing
recording reported while the others run, and the merged scanpaths.csv / aoi_metrics.csv."""

from __future__ import annotations

import csv


def test_manifest_with_a_missing_trial(tmp_path, capsys):
    from hpt4m_app.cli import main
    from hpt4m.metrics.fixations import PUPIL_AOI_METRICS_COLUMNS

    gone = tmp_path / "recordings" / "gone.oni"
    manifest = tmp_path / "study.yaml"
    manifest.write_text("trials:\n"
                        "  - {trial: 'synthetic:two-balls', participant: P1, condition: a, site: lab}\n"
                        "  - {trial: recordings/gone.oni, participant: P2, condition: b}\n")
    out = tmp_path / "out"
    rc = main(["batch", "--manifest", str(manifest), "--out", str(out), "--sequential", "--frames", "8",
               "--pose", "truth"])
    err = capsys.readouterr().err
    assert rc == 1  # one trial failed
    assert f"manifest row 2: trial {gone} does not exist; the other trials go on" in err
    with open(out / "trials.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    header = list(rows[0])
    assert header[:5] == ["trial", "participant", "condition", "site", "source"]  # carried right after the trial's name
    ok = [r for r in rows if r["trial"] == "two-balls"]
    bad = [r for r in rows if r["trial"] == "gone"]
    assert ok and all(r["status"] == "ok" and r["participant"] == "P1" and r["site"] == "lab" for r in ok)
    assert len(bad) == 1 and bad[0]["status"] == "failed" and "does not exist" in bad[0]["error"]
    assert bad[0]["participant"] == "P2" and bad[0]["condition"] == "b" and bad[0]["site"] == ""
    assert {"scanpath_visits", "stationary_entropy_bits", "transition_entropy_bits"} <= set(header)

    import pyarrow.parquet as pq

    table = pq.read_table(out / "trials.parquet")
    assert table.num_rows == len(rows) and table.column_names == header
    assert table.column("participant").to_pylist() == [r["participant"] for r in rows]

    with open(out / "aoi_metrics.csv", newline="") as fh:
        aoi = list(csv.reader(fh))
    assert tuple(aoi[0]) == PUPIL_AOI_METRICS_COLUMNS
    assert all(r[1] == "two-balls" for r in aoi[1:])  # recording id: the trial's folder
    with open(out / "scanpaths.csv", newline="") as fh:
        head = next(csv.reader(fh))
    assert head == ["trial", "participant", "condition", "site", "person", "order", "aoi", "instance_id", "start_s",
                    "end_s", "duration_s", "yaw_deg", "pitch_deg"]


def test_a_manifest_column_named_like_a_figure_is_refused(tmp_path, capsys):
    from hpt4m_app.cli import main

    (tmp_path / "m.csv").write_text("trial,condition,dwell_s\nsynthetic:two-balls,a,3.0\n")
    assert main(["batch", "--manifest", str(tmp_path / "m.csv"), "--out", str(tmp_path / "out"), "--sequential"]) == 2
    assert "column dwell_s would overwrite trials.csv's own; rename it (e.g. planned_dwell_s)" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()  # refused before anything ran
