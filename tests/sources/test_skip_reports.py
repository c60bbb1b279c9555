"""Every reader reports each frame it drops through FrameSource.report_skip: `skipped` and the `on_skip` callback."""

from __future__ import annotations

import json

from hpt4m_app.cli import main
from hpt4m.sources import open_source
from hpt4m.sources.recording import RecordingWriter
from hpt4m.types import Frame, Intrinsics

from tests.helpers import make_frame_arrays, write_image_folder, write_tum


def _truncate(path) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def test_process_reports_a_truncated_color_png(tmp_path, capsys):
    tum = write_tum(tmp_path / "tum", n=150)
    victim = sorted((tum / "rgb").iterdir())[37]
    _truncate(victim)
    out = tmp_path / "run"
    assert main(["process", str(tum), "--out", str(out), "--crops-every", "0"]) == 0
    cap = capsys.readouterr()
    assert "processed 149 frames" in cap.out
    assert f"skipped frame 37: {victim}: colour image missing or corrupt" in cap.err
    assert "skipped 1 unreadable frame (37); see frames_skipped in summary.json" in cap.err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["frames"] == 149
    assert summary["frames_skipped"] == [{"index": 37, "reason": f"{victim}: colour image missing or corrupt"}]


def test_clean_run_has_an_empty_frames_skipped(tmp_path):
    out = tmp_path / "run"
    assert main(["process", str(write_tum(tmp_path / "tum")), "--out", str(out)]) == 0
    assert json.loads((out / "summary.json").read_text())["frames_skipped"] == []


def test_missing_depth_file_is_a_skipped_frame(tmp_path):
    tum = write_tum(tmp_path / "tum", n=5)
    sorted((tum / "depth").iterdir())[2].unlink()
    seen = []
    with open_source(tum) as src:
        src.on_skip = lambda i, why: seen.append((i, why))
        frames = list(src)
    assert [f.index for f in frames] == [0, 1, 3, 4]
    assert [i for i, _ in seen] == [2] and "depth image missing or corrupt" in seen[0][1] and src.skipped == seen


def test_image_folder_and_recording_report_through_on_skip(tmp_path):
    folder = write_image_folder(tmp_path / "images", 4)
    intr = Intrinsics(64, 48, 50.0, 50.0, 31.5, 23.5)
    with RecordingWriter(tmp_path / "rec", intr) as w:
        for i in range(4):
            c, d = make_frame_arrays(i)
            w.write(Frame(color=c, depth=d, intrinsics=intr, timestamp=i / 30, index=i))
    _truncate(folder / "color/0001.png")
    _truncate(sorted((tmp_path / "rec" / "depth").iterdir())[3])
    for path, lost in ((folder, 1), (tmp_path / "rec", 3)):
        seen = []
        with open_source(path) as src:
            src.on_skip = lambda i, why: seen.append(i)
            n = len(list(src))
        assert n == 3 and seen == [lost] and [i for i, _ in src.skipped] == [lost], path
