"""Bounded allocation (hpt4m/sources/limits.py): a header claiming a huge image or record is refused, before its
memory is allocated, with a message naming the config key (source.max_image_pixels / source.max_record_bytes)."""

from __future__ import annotations

import shutil
import struct
import subprocess
import sys
import zlib

import numpy as np
import pytest

from hpt4m.config import SourceConfig, load_config
from hpt4m.errors import SourceError
from hpt4m.sources import open_source
from tests.fuzz import builders
from tests.helpers import H, W
from tests.paths import REPO


def png_header_only(width: int, height: int) -> bytes:
    """A PNG whose IHDR (with a right CRC) claims width x height 8-bit RGB, and no pixel data."""
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    chunk = lambda kind, body: struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IEND", b"")


def test_the_limits_are_in_the_config_with_ranges():
    cfg = load_config()
    assert cfg.source.max_image_pixels == SourceConfig().max_image_pixels == 50_000_000
    assert cfg.source.max_record_bytes == 256 * 1024 * 1024
    from hpt4m.errors import ConfigError

    with pytest.raises(ConfigError, match="max_image_pixels"):
        load_config(overrides={"source": {"max_image_pixels": 10}})


def test_a_png_claiming_100000_by_100000_is_refused_at_open(tmp_path):
    folder = builders.write_image_folder(tmp_path / "f", n=2)
    (folder / "color/0000.png").write_bytes(png_header_only(100_000, 100_000))
    with pytest.raises(SourceError) as e:
        open_source(folder)
    msg = str(e.value)
    assert "10,000,000,000 pixels" in msg and "source.max_image_pixels = 50,000,000" in msg and "0000.png" in msg


def test_a_later_frame_claiming_a_huge_image_is_skipped_with_the_limit_named(tmp_path):
    folder = builders.write_image_folder(tmp_path / "f", n=3)
    (folder / "depth/0001.png").write_bytes(png_header_only(12_000, 12_000))  # 1.44e8 px: under OpenCV's own cap
    with open_source(folder) as src:
        frames = list(src)
    assert [f.index for f in frames] == [0, 2]
    (index, reason), = src.skipped
    assert index == 1 and "12000x12000 image (144,000,000 pixels)" in reason and "source.max_image_pixels" in reason


def test_the_configured_image_limit_is_the_one_applied(tmp_path):
    folder = builders.write_image_folder(tmp_path / "f", n=2)  # 64 x 48 = 3072 px
    with pytest.raises(SourceError, match=r"64x48 image \(3,072 pixels\), more than source.max_image_pixels = 3,000"):
        open_source(folder, limits=SourceConfig(max_image_pixels=3000))
    with open_source(folder, limits=SourceConfig(max_image_pixels=3072)) as src:
        assert len(list(src)) == 2


def _oni_with_mode(path, width: int, height: int):
    """The builder's .oni with the colour node's xnMapOutputMode claiming width x height (same byte length)."""
    data = bytearray(builders.write_oni(path, n=3, depth_codec="NONE").read_bytes())
    key = b"xnMapOutputMode\0"
    first = data.find(key)
    second = data.find(key, first + 1)  # node 2: colour
    at = second + len(key) + 4  # after the property's u32 size
    assert struct.unpack_from("<III", data, at) == (W, H, 30)
    struct.pack_into("<III", data, at, width, height, 30)
    path.write_bytes(bytes(data))
    return path


def test_an_oni_frame_claiming_a_huge_image_is_refused_before_decoding(tmp_path):
    oni = _oni_with_mode(tmp_path / "big.oni", 100_000, 100_000)
    with open_source(oni) as src:
        frames = list(src)
    assert frames == [] and len(src.skipped) == 3
    assert all("100000x100000" in r and "source.max_image_pixels" in r for _, r in src.skipped)


def test_an_oni_record_larger_than_the_limit_stops_the_scan_with_the_key_named(tmp_path):
    oni = builders.write_oni(tmp_path / "a.oni", n=3, depth_codec="NONE")  # each colour record: 9216 bytes of RGB
    with pytest.raises(SourceError) as e:
        open_source(oni, limits=SourceConfig(max_record_bytes=4096))
    assert "source.max_record_bytes = 4,096" in str(e.value) and "no complete depth and colour frames" in str(e.value)
    with open_source(oni, limits=SourceConfig(max_record_bytes=16384)) as src:
        assert len(list(src)) == 3


def test_an_oni_record_claiming_gigabytes_is_refused_not_read(tmp_path):
    """The damaged .oni once read into 21 GB: a record's payload size field set to 3 GB inside a file that is made
    as long (sparse), so that only the limit, not the file's end, stops it."""
    oni = builders.write_oni(tmp_path / "a.oni", n=3, depth_codec="NONE")
    data = bytearray(oni.read_bytes())
    at = data.find(b"NIR\0" + struct.pack("<I", 0x0A))  # the first NewData record (depth frame 0)
    struct.pack_into("<I", data, at + 16, 3 * 1024 ** 3)  # its payload size
    with open(oni, "wb") as f:
        f.write(data)
        f.truncate(len(data) + 3 * 1024 ** 3)  # a sparse tail: the record "fits" in the file
    with pytest.raises(SourceError, match=r"claims 3,221,225,\d+ bytes, more than source.max_record_bytes"):
        open_source(oni)


def test_a_16z_stream_expanding_past_its_frame_is_refused():
    from hpt4m.errors import FrameError
    from hpt4m.sources.oni_file import decode_16z

    stream = struct.pack("<H", 7) + bytes([0xEF]) * 1000  # each run byte repeats the value 30 times
    with pytest.raises(FrameError, match="decodes to 30001 pixels, expected 3072"):
        decode_16z(stream, expected=W * H)


def test_a_bag_image_claiming_a_huge_size_is_skipped_with_the_key_named(tmp_path):
    ts = builders.ros2_typestore()
    pairs = [builders.valid_image_pair(ts, i) for i in range(3)]
    c, d = pairs[1]
    pairs[1] = (c, builders.image_message(ts, c.header.stamp.sec * 10**9 + c.header.stamp.nanosec, encoding="16UC1",
                                          height=100_000, width=100_000, step=200_000, data=d.data))
    bag = builders.write_bag(tmp_path / "b2", pairs)
    with open_source(bag) as src:
        frames = list(src)
    assert len(frames) == 2
    (index, reason), = src.skipped
    assert index == 1 and "/camera/depth/image_raw" in reason and "source.max_image_pixels" in reason


def test_a_bag_message_larger_than_the_record_limit_is_skipped(tmp_path):
    ts = builders.ros2_typestore()
    bag = builders.write_bag(tmp_path / "b2", [builders.valid_image_pair(ts, i) for i in range(2)])
    with pytest.raises(SourceError, match="source.max_record_bytes = 4,096"):
        # every colour message (9216 bytes of RGB) is over the limit: the first frame cannot be read at open
        open_source(bag, limits=SourceConfig(max_record_bytes=4096))


def test_process_applies_the_config_limit_and_exits_with_one_line(tmp_path):
    folder = builders.write_image_folder(tmp_path / "f", n=2)
    cfg = tmp_path / "small.yaml"
    cfg.write_text("source:\n  max_image_pixels: 1000\n")
    r = subprocess.run([sys.executable, "-m", "hpt4m_app.cli", "--config", str(cfg), "process", str(folder), "--out", str(tmp_path / "o")], cwd=REPO, capture_output=True, text=True, timeout=120)
    assert r.returncode != 0 and "Traceback" not in r.stderr
    assert "source.max_image_pixels = 1,000" in r.stderr, r.stderr
