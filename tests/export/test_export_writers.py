"""Each exporter's file read back (PLY with read_ply, CSV with csv, JSONL with json), and the registry's rules."""

from __future__ import annotations

import csv
import io
import json

import numpy as np
import pytest

from hpt4m.errors import ConfigError, HPT4MError
from hpt4m.export import (
    DEFAULT_EXPORTERS,
    ExportContext,
    Exporter,
    close_exporters,
    exporter_names,
    get_exporter,
    make_exporters,
    parse_export_spec,
    register_exporter,
)
from hpt4m.export.events_jsonl import write_events_jsonl
from hpt4m.export.instances_csv import write_instances_csv
from hpt4m.export.ply import THERMAL_COMMENT, read_ply, write_ply
from hpt4m.export.summary_json import write_json
from hpt4m.ooi.candidates import Candidate
from hpt4m.ooi.instance_map import TABLE_COLUMNS, MapParams, OOIMap
from hpt4m.ooi.slice_search import SliceSearchResult


def _cloud(n=50, seed=3):
    rng = np.random.default_rng(seed)
    return (rng.normal(size=(n, 3)).astype(np.float32), rng.integers(0, 256, (n, 3)).astype(np.uint8),
            rng.uniform(0, 1, n).astype(np.float32))


def test_ply_round_trip_with_heat_and_comment(tmp_path):
    p, c, h = _cloud()
    write_ply(tmp_path / "t.ply", p, c, h, comment=THERMAL_COMMENT)
    p2, c2, h2 = read_ply(tmp_path / "t.ply")
    assert np.array_equal(p, p2) and np.array_equal(c, c2) and np.array_equal(h, h2)
    head = (tmp_path / "t.ply").read_bytes()[:200]
    assert head.startswith(b"ply\nformat binary_little_endian 1.0\ncomment HPT4M thermal map")


def test_ply_without_heat_reads_back_and_opens_in_open3d(tmp_path):
    import open3d as o3d

    p, c, _ = _cloud(20)
    write_ply(tmp_path / "n.ply", p, c)
    p2, c2, h2 = read_ply(tmp_path / "n.ply")
    assert h2 is None and np.array_equal(p, p2) and np.array_equal(c, c2)
    pc = o3d.io.read_point_cloud(str(tmp_path / "n.ply"))
    assert np.allclose(np.asarray(pc.points), p, atol=1e-6) and np.allclose(np.asarray(pc.colors), c / 255.0)


def test_ply_bad_input(tmp_path):
    p, c, h = _cloud(10)
    with pytest.raises(ValueError, match="disagree"):
        write_ply(tmp_path / "x.ply", p, c[:5], h)
    (tmp_path / "junk.ply").write_bytes(b"not a ply at all")
    with pytest.raises(HPT4MError, match="not a PLY"):
        read_ply(tmp_path / "junk.ply")
    (tmp_path / "ascii.ply").write_bytes(b"ply\nformat ascii 1.0\nelement vertex 0\nend_header\n")
    with pytest.raises(HPT4MError, match="binary little-endian"):
        read_ply(tmp_path / "ascii.ply")


def _ooi_map() -> OOIMap:
    m = OOIMap(MapParams(dwell_time=1.0, confident_score=0.5))
    scores = {"green_bottle": 0.9, "red_ball": 0.0, "background": 0.1}
    m.add_candidates([Candidate(np.array([1.0, 2.0, 0.5]), np.array([0.1, 0.1, 0.3]), (0, 0, 10, 10),
                                np.ones((10, 10), bool), 50, scores)], t=0.0)
    for i in range(40):  # 1.3 s of confident bottle: a dwell, so the type is found
        m.add_search(SliceSearchResult(i, i / 30.0, [], best_level=60.0, best_class="green_bottle", best_score=0.9))
    return m


def test_instances_csv_and_events_jsonl_read_back(tmp_path):
    m = _ooi_map()
    write_instances_csv(tmp_path / "i.csv", m)
    rows = list(csv.DictReader(io.StringIO((tmp_path / "i.csv").read_text())))
    assert list(rows[0]) == list(TABLE_COLUMNS) and len(rows) == len(m.instances) == 1
    assert rows[0]["cls"] == "green_bottle" and float(rows[0]["x"]) == 1.0 and float(rows[0]["z"]) == 0.5
    write_events_jsonl(tmp_path / "e.jsonl", m.events)
    events = [json.loads(line) for line in (tmp_path / "e.jsonl").read_text().splitlines()]
    assert events == json.loads(json.dumps([e.to_dict() for e in m.events], default=float)) and events[0]["event"] == "ooi_type"
    assert events[0]["cls"] == "green_bottle"


def test_write_json_round_trip(tmp_path):
    doc = {"a": np.float32(0.5), "b": [1, 2], "c": {"d": None}}
    write_json(tmp_path / "d.json", doc)
    assert json.loads((tmp_path / "d.json").read_text()) == {"a": 0.5, "b": [1, 2], "c": {"d": None}}


def test_builtin_names_and_unknown_name():
    assert exporter_names()[: len(DEFAULT_EXPORTERS)] == list(DEFAULT_EXPORTERS)
    assert get_exporter("thermal-ply").name == "thermal-ply"
    with pytest.raises(ConfigError, match="unknown exporter 'nope'.*thermal-ply"):
        get_exporter("nope")
    with pytest.raises(ConfigError, match="NAME or NAME=PATH"):
        parse_export_spec("frames=")
    assert parse_export_spec("frames=f.csv") == ("frames", {"path": "f.csv"})


def test_a_taken_name_is_refused_unless_it_is_the_same_class():
    class Clash(Exporter):
        name = "frames"

    with pytest.raises(ConfigError, match="exporter 'frames' is already registered as "
                                          "hpt4m.export.frames_csv:FramesCsvExporter .pass replace=True"):
        register_exporter(Clash)
    frames = get_exporter("frames")
    assert register_exporter(frames) is frames and get_exporter("frames") is frames  # the same class: a no-op
    with pytest.raises(ConfigError, match="non-empty `name`"):
        register_exporter(type("Nameless", (Exporter,), {}))


class _Recorder(Exporter):
    """Records the order of close() calls and what the summary held then (not registered: built directly)."""

    closed: list = []

    def close(self, summary):
        self.closed.append((self.ctx.options["tag"], list(summary["files"])))
        return [self.ctx.options["tag"] + ".txt"]


class _LastRecorder(_Recorder):
    closes_last = True


@pytest.fixture
def recorders():
    """This test's writers, registered for it only."""
    from hpt4m.export import unregister_exporter

    register_exporter(type("R1", (_Recorder,), {"name": "rec-1"}))
    register_exporter(type("R2", (_LastRecorder,), {"name": "rec-last"}))
    register_exporter(type("R3", (_Recorder,), {"name": "rec-3"}))
    yield
    for name in ("rec-1", "rec-last", "rec-3"):
        unregister_exporter(name)


def test_closes_last_sees_every_other_writers_files(tmp_path, recorders):
    _Recorder.closed = []
    ctx = ExportContext(out_dir=tmp_path, config=None, source="s", fps=30.0, engine=None)
    built = make_exporters(["rec-last", "rec-1", "rec-3", "rec-1"], lambda name: ctx,
                           {n: {"tag": n} for n in ("rec-1", "rec-3", "rec-last")})
    assert [e.name for e in built] == ["rec-1", "rec-3", "rec-last"]  # once each, the last-closing one at the end
    summary = close_exporters(built)
    assert _Recorder.closed == [("rec-1", []), ("rec-3", ["rec-1.txt"]), ("rec-last", ["rec-1.txt", "rec-3.txt"])]
    assert summary["files"] == ["rec-1.txt", "rec-3.txt", "rec-last.txt"]
