"""TUM, image-folder and the shared real samples."""

import json
import logging

import cv2
import numpy as np
import pytest

from hpt4m_app.cli import main
from hpt4m.errors import SourceError
from hpt4m.sources import open_source

from tests.helpers import H, W, make_frame_arrays, write_image_folder


def test_tum_folder_pairs_by_timestamp_and_scales_depth(tum_dir, capsys):
    with open_source(tum_dir) as src:
        assert src.kind == "tum" and src.frame_count == 4 and src.seekable
        assert src.intrinsics.fx == 50.0 and src.intrinsics.cy == 23.5
        frames = list(src)
        assert [f.index for f in frames] == [0, 1, 2, 3]
        assert all(b.timestamp > a.timestamp for a, b in zip(frames, frames[1:]))
        for i, f in enumerate(frames):
            c, d = make_frame_arrays(i)
            assert np.array_equal(f.color, c)
            np.testing.assert_allclose(f.depth, d, atol=1e-4)  # 5000/m quantises to 0.2 mm
            assert f.depth[0, 0] == 0.0
        src.seek(2)
        assert src.read().index == 2
    assert main(["info", str(tum_dir), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["kind"] == "tum" and info["frames"] == 4 and info["resolution"] == f"{W}x{H}"


def test_corrupt_frame_is_skipped_and_reported(tum_dir, caplog):
    victim = sorted((tum_dir / "depth").iterdir())[1]
    victim.write_bytes(b"\x89PNG\r\n\x1a\nnot really")
    with caplog.at_level(logging.WARNING), open_source(tum_dir) as src:
        frames = list(src)
    assert [f.index for f in frames] == [0, 2, 3]
    assert [i for i, _ in src.skipped] == [1] and "corrupt" in src.skipped[0][1]
    assert "skipping frame 1" in caplog.text


def test_mismatched_depth_size_is_named(tum_dir, caplog):
    victim = sorted((tum_dir / "depth").iterdir())[0]
    cv2.imwrite(str(victim), np.zeros((10, 10), np.uint16))
    with caplog.at_level(logging.WARNING), open_source(tum_dir) as src:
        frames = list(src)
    assert len(frames) == 3 and "depth and colour sizes differ" in src.skipped[0][1]


def test_image_folder_with_default_intrinsics_note(tmp_path):
    write_image_folder(tmp_path, 3, color_ext="jpg")
    with open_source(tmp_path) as src:
        assert src.kind == "image_folder" and src.frame_count == 3
        assert "Kinect v1" in src.info()["note"]
        assert src.intrinsics.fx == pytest.approx(525.0 * W / 640)
        f = src.read()
        np.testing.assert_allclose(f.depth, make_frame_arrays(0)[1], atol=6e-4)


@pytest.mark.parametrize("uri, fragment", [
    ("/no/such/folder", "no such file or folder"),
    ("ftp:thing", "unknown source scheme 'ftp:'"),
])
def test_bad_uris(uri, fragment):
    with pytest.raises(SourceError, match=fragment):
        open_source(uri)


def test_info_cli_reports_bad_input_in_one_line(capsys):
    assert main(["info", "/no/such/folder"]) == 2
    err = capsys.readouterr().err
    assert "no such file or folder" in err and "Traceback" not in err


def test_real_slambook_kinect_folder(real):
    src = open_source(real / "slambook2_kinect_rgbd" / "ch5_rgbd", fx=518.0, fy=519.0, cx=325.5, cy=253.5)
    assert src.frame_count == 5 and src.info()["resolution"] == "640x480"
    f = src.read()
    valid = f.depth[f.depth > 0]
    assert 0.3 < np.median(valid) < 10.0  # a real room in metres, not mm
    assert src.intrinsics.fx == 518.0


def test_real_redwood_folder_reads_primesense_json(real):
    src = open_source(real / "open3d_redwood_rgbd")
    assert src.frame_count == 5 and (src.intrinsics.fx, src.intrinsics.cx) == (525.0, 319.5)
    assert "camera_primesense.json" in src.info()["note"]
    f = src.read()
    assert 0.3 < np.median(f.depth[f.depth > 0]) < 6.0


def test_real_tum_nyu_sun3d_depth_formats_agree_on_metres(real, tmp_path):
    other = real / "open3d_redwood_rgbd" / "other_formats"
    for name, fmt, color in (("TUM", "tum", "TUM_color.png"), ("NYU", "nyu", "NYU_color.ppm"), ("SUN", "sun3d", "SUN_color.jpg")):
        d = tmp_path / name
        (d / "color").mkdir(parents=True)
        (d / "depth").mkdir()
        (d / "color" / ("0" + other.joinpath(color).suffix)).write_bytes(other.joinpath(color).read_bytes())
        dep = other / f"{name}_depth.{'pgm' if name == 'NYU' else 'png'}"
        (d / "depth" / ("0" + dep.suffix)).write_bytes(dep.read_bytes())
        src = open_source(d, depth_format=fmt)
        f = src.read()
        assert f is not None, src.skipped
        med = float(np.median(f.depth[f.depth > 0]))
        assert 0.4 < med < 8.0, (name, med)


def test_real_tum_pair_from_slambook(real):
    raw = cv2.imread(str(real / "slambook2_kinect_rgbd" / "ch7_tum_pair" / "1_depth.png"), cv2.IMREAD_UNCHANGED)
    from hpt4m.sources.image_folder import decode_depth

    m = decode_depth(raw, "tum")
    assert m.dtype == np.float32 and 0.3 < np.median(m[m > 0]) < 5.0
