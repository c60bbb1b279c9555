"""`.oni` playback in pure Python/numpy: the ONI container and its 16zT / 16z / uncompressed / JPEG codecs.

Why not OpenNI2's own playback: with Debian's libopenni2-0 (2.2.0.33) the OniFile driver delivers *no frame at
all* from recordings whose streams carry no `xnCropping` property record, and OpenNI2's Recorder writes none for
devices that lack the cropping property (the Dummy device among them). PlayerStream::OnNewDataCallback asks the
source for ONI_STREAM_PROPERTY_CROPPING, gets an error and returns before raising the frame (the XN_ASSERT there
is compiled out), so readFrame/waitForAnyStream time out at every playback speed; seeking such a file then
blocks forever inside the driver (its seek-complete event is never set when the seek fails). Verified: patching
an `xnCropping` record into the same file makes OpenNI2 deliver frames; gdb shows the driver's new-frame
callback is never reached without it. So every `.oni` file is read here, always (the library path is not tried);
recordings are still made by the real OpenNI2 recorder (`openni2.record_oni`).

Layout (OpenNI2 Source/Drivers/OniFile/DataRecords.cpp, PlayerNode.cpp): a 24-byte header
(b"NI10", version u8,u8,u16,u32, max timestamp u64, max node id u32), then records: b"NIR\\0", type u32,
node id u32, fields size u32 (header included), payload size u32, undo position u64 (u32 before file format
1.0.1.0), the record's fields, then its payload. NewData fields: timestamp u64 (microseconds), frame number u32;
the payload is one compressed frame. The file's own seek tables are not needed: opening scans the record
headers (seeking over payloads) and indexes every frame, which also copes with truncated files and with
recordings cut before the recorder wrote its seek tables.
"""

from __future__ import annotations

import logging
import struct
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional

import cv2
import numpy as np

from ..errors import FrameError, SourceError
from ..types import Frame, Intrinsics
from .base import IndexedFrameSource
from .limits import check_image_bytes, check_pixels, check_record_bytes, current

log = logging.getLogger(__name__)

MAGIC = b"NI10"
REC_MAGIC = b"NIR\0"
# record types (DataRecords.h)
NODE_ADDED_1_0_0_4, INT_PROP, REAL_PROP, STRING_PROP, GENERAL_PROP = 0x02, 0x03, 0x04, 0x05, 0x06
NODE_REMOVED, NODE_DATA_BEGIN, NODE_STATE_READY, NEW_DATA, END = 0x07, 0x08, 0x09, 0x0A, 0x0B
NODE_ADDED_1_0_0_5, NODE_ADDED, SEEK_TABLE = 0x0C, 0x0D, 0x0E
NODE_DEPTH, NODE_IMAGE, NODE_IR = 2, 3, 4
# ONI pixel formats
DEPTH_1_MM, DEPTH_100_UM, RGB888, YUV422, GRAY8, GRAY16, JPEG, YUYV = 100, 101, 200, 201, 202, 203, 204, 205
# OpenNI1 XnPixelFormat (xnPixelFormat) -> ONI pixel format, for files without oniPixelFormat
_XN_PIXEL = {1: RGB888, 2: YUV422, 3: GRAY8, 4: GRAY16, 5: JPEG}


# --------------------------------------------------------------------------- codecs
def decode_16z(data: bytes | np.ndarray, embedded_table: bool = False, expected: Optional[int] = None) -> np.ndarray:
    """Decode XnStreamUncompressDepth16Z / ...WithEmbTable (codecs "16zP" / "16zT") into uint16 values.

    The stream is a first value, then tokens: a byte < 0xE0 holds two 4-bit deltas (value -= nibble - 6);
    low nibble 0xD ends with one delta, 0xF escapes to a following byte (>= 0x80: delta b - 192, else a
    big-endian 15-bit absolute value in two bytes); 0xFF is the same escape alone; 0xE1..0xEF repeat the
    value 2*(b - 0xE0) times. 16zT first stores a table (count u16, values u16) and codes indices into it.
    Only the walk over escape bytes is a Python loop; everything else is vectorised.
    expected: the pixel count the frame must hold; a stream decoding to another count is refused before the
    values are expanded (a run token alone expands one byte into 30 values).
    """
    b = np.frombuffer(data, dtype=np.uint8) if not isinstance(data, np.ndarray) else data
    table, pos = _embedded_table(b) if embedded_table else (None, 0)
    if b.size < pos + 2:
        raise FrameError("16z frame too short")
    first = int(b[pos]) | int(b[pos + 1]) << 8
    s = b[pos + 2:].astype(np.int64)
    n = s.size
    lo, hi = s & 0x0F, s >> 4
    starts = np.flatnonzero(~_escape_arguments(s, lo)[:n])  # token starts: every byte but an escape's arguments
    c, clo, chi = s[starts], lo[starts], hi[starts]
    nxt = np.concatenate([s, [0, 0]])
    a1, a2 = nxt[starts + 1], nxt[starts + 2]
    small = c < 0xE0
    kind_pair = small & (clo != 0x0F) & (clo != 0x0D)
    kind_one = small & (clo == 0x0D)
    kind_esc = small & (clo == 0x0F)
    kind_ff = c == 0xFF
    kind_run = ~small & ~kind_ff
    counts = np.where(kind_pair | kind_esc, 2, np.where(kind_one | kind_ff, 1, 0))
    counts = np.where(kind_run, 2 * (c - 0xE0), counts)
    total = int(counts.sum())
    if expected is not None and total + 1 != expected:
        raise FrameError(f"16z frame decodes to {total + 1} pixels, expected {expected}")
    tok = np.repeat(np.arange(starts.size), counts)
    first_op = np.cumsum(counts) - counts
    within = np.arange(total) - first_op[tok]
    lot, hit = clo[tok], chi[tok]
    a1t, a2t = a1[tok], a2[tok]
    esc_op = (kind_esc[tok] & (within == 1)) | kind_ff[tok]
    absolute = esc_op & ((a1t & 0x80) == 0)
    delta = np.zeros(total, dtype=np.int64)
    delta = np.where(small[tok] & (within == 0), hit - 6, delta)
    delta = np.where(kind_pair[tok] & (within == 1), lot - 6, delta)
    delta = np.where(esc_op & ~absolute, a1t - 192, delta)
    setval = (a1t << 8) + a2t
    # value[k] = last absolute value at or before k, minus the deltas since it
    ops_delta = np.concatenate([[0], np.where(absolute, 0, delta)])
    is_set = np.concatenate([[True], absolute])
    setv = np.concatenate([[first], setval])
    cum = np.cumsum(ops_delta)
    idx = np.where(is_set, np.arange(total + 1), 0)
    last = np.maximum.accumulate(idx)
    values = (setv[last] - (cum - cum[last])) & 0xFFFF
    if table is not None:
        if values.size and int(values.max()) >= table.size:
            raise FrameError(f"16zT index {int(values.max())} beyond its {table.size}-entry table")
        return table[values].astype(np.uint16)
    return values.astype(np.uint16)


def _embedded_table(b: np.ndarray) -> tuple[np.ndarray, int]:
    """16zT's value table (count u16, values u16) at the start of a frame, and where the stream after it starts."""
    if b.size < 2:
        raise FrameError("16zT frame shorter than its table header")
    n_tab = int(b[0]) | int(b[1]) << 8
    if b.size < 2 + 2 * n_tab + 2:
        raise FrameError(f"16zT frame too short for its {n_tab}-entry table")
    table = b[2: 2 + 2 * n_tab].view("<u2") if (2 * n_tab) else np.zeros(0, np.uint16)
    return table, 2 + 2 * n_tab


def _escape_arguments(s: np.ndarray, lo: np.ndarray) -> np.ndarray:
    """(n + 2,) bool: the bytes of stream `s` that are arguments of an escape (one byte >= 0x80, else two), not
    tokens. An escape's argument may itself look like an escape, so this walks the escapes in order (the only
    Python loop of the decoder, over escapes only)."""
    n = s.size
    esc_pos = np.flatnonzero(((s < 0xE0) & (lo == 0x0F)) | (s == 0xFF))
    is_arg = np.zeros(n + 2, dtype=bool)
    p, k, ne = 0, 0, esc_pos.size
    while k < ne:
        if esc_pos[k] < p:  # the escape was an argument byte of the previous one
            k = int(np.searchsorted(esc_pos, p))
            if k >= ne:
                break
        e = int(esc_pos[k])
        if e + 1 >= n:
            raise FrameError("16z frame ends inside an escape")
        nb = 1 if s[e + 1] & 0x80 else 2
        if nb == 2 and e + 2 >= n:
            raise FrameError("16z frame ends inside an absolute value")
        is_arg[e + 1: e + 1 + nb] = True
        p = e + 1 + nb
        k += 1
    return is_arg


# --------------------------------------------------------------------------- container
@dataclass
class _Node:
    node_id: int
    name: str
    type: int
    codec: str
    declared_frames: int = 0
    props: dict[str, Any] = field(default_factory=dict)
    frames: list[tuple[int, int, int, int, tuple]] = field(default_factory=list)  # (pos, size, ts_us, number, mode)

    def mode(self) -> tuple:
        """(width, height, fps, oni pixel format, required frame size) from the current properties."""
        w, h, fps = self.props.get("xnMapOutputMode", (0, 0, 0))
        fmt = self.props.get("oniPixelFormat")
        if fmt is None:
            fmt = DEPTH_1_MM if self.type == NODE_DEPTH else _XN_PIXEL.get(int(self.props.get("xnPixelFormat", 1)), RGB888)
        return (int(w), int(h), int(fps), int(fmt), int(self.props.get("oniRequiredFrameSize", 0)))


class OniFile:
    """Index of an .oni file: its nodes and the position of every frame. Raises SourceError when unreadable."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self.truncated: Optional[str] = None
        self.nodes: dict[int, _Node] = {}
        self.limits = current()
        self._f = open(self.path, "rb")
        try:
            self._scan()
        except Exception:
            self._f.close()
            raise

    def close(self) -> None:
        self._f.close()

    def _scan(self) -> None:
        f = self._f
        size = self.path.stat().st_size
        head = f.read(24)
        if len(head) < 24 or head[:4] != MAGIC:
            raise SourceError(f"{self.path}: not an OpenNI2 recording (starts with {head[:4]!r}, expected b'NI10'); corrupt or truncated?")
        major, minor, maint, build = struct.unpack_from("<BBHI", head, 4)
        self.version = (major, minor, maint, build)
        self.wide = (major, minor, maint) >= (1, 0, 1)  # 64-bit undo positions from file format 1.0.1.0
        hsize = 28 if self.wide else 24
        pos = 24
        while True:
            if pos + hsize > size:
                self.truncated = f"the file ends at byte {size} without an end record (truncated?)"
                return
            f.seek(pos)
            h = f.read(hsize)
            magic, rtype, node_id, fields_size, payload_size = struct.unpack_from("<4sIIII", h)
            if magic != REC_MAGIC or fields_size < hsize:
                self.truncated = f"no valid record at byte {pos} (corrupt or truncated file)"
                return
            if fields_size + payload_size > self.limits.max_record_bytes:
                self.truncated = (f"the record at byte {pos} claims {fields_size + payload_size:,} bytes, more than "
                                  f"source.max_record_bytes = {self.limits.max_record_bytes:,} (damaged file?)")
                return
            end = pos + fields_size + payload_size
            if end > size:
                self.truncated = f"the record at byte {pos} runs past the end of the file ({size} bytes; truncated?)"
                return
            if rtype == END:
                return
            fields = f.read(fields_size - hsize) if rtype != NEW_DATA else f.read(12)
            try:
                self._record(rtype, node_id, fields, pos + fields_size, payload_size)
            except (struct.error, UnicodeDecodeError, IndexError) as e:
                raise SourceError(f"{self.path}: malformed record (type {rtype}) at byte {pos}: {e}") from None
            pos = end

    @staticmethod
    def _string(buf: bytes, off: int) -> tuple[str, int]:
        n = struct.unpack_from("<I", buf, off)[0]
        raw = buf[off + 4: off + 4 + n]
        if len(raw) != n:
            raise IndexError("string runs past its record")
        return raw.split(b"\0", 1)[0].decode("latin-1"), off + 4 + n

    def _record(self, rtype: int, node_id: int, fields: bytes, payload_pos: int, payload_size: int) -> None:
        if rtype in (NODE_ADDED, NODE_ADDED_1_0_0_5, NODE_ADDED_1_0_0_4):
            name, off = self._string(fields, 0)
            ntype, codec = struct.unpack_from("<I4s", fields, off)
            frames = struct.unpack_from("<I", fields, off + 8)[0] if rtype != NODE_ADDED_1_0_0_4 else 0
            self.nodes[node_id] = _Node(node_id, name, ntype, codec.rstrip(b"\0").decode("latin-1"), frames)
        elif rtype in (INT_PROP, REAL_PROP, STRING_PROP, GENERAL_PROP):
            node = self.nodes.get(node_id)
            if node is None:
                return
            name, off = self._string(fields, 0)
            n = struct.unpack_from("<I", fields, off)[0]
            data = fields[off + 4: off + 4 + n]
            if rtype == INT_PROP:
                node.props[name] = struct.unpack_from("<q", data)[0]
            elif rtype == REAL_PROP:
                node.props[name] = struct.unpack_from("<d", data)[0]
            elif rtype == STRING_PROP:
                node.props[name] = data.split(b"\0", 1)[0].decode("latin-1")
            elif name == "xnMapOutputMode" and len(data) >= 12:
                node.props[name] = struct.unpack_from("<III", data)
            elif name == "xnFOV" and len(data) >= 16:
                node.props[name] = struct.unpack_from("<dd", data)
            else:
                node.props[name] = data
        elif rtype == NEW_DATA:
            node = self.nodes.get(node_id)
            if node is not None:
                ts, number = struct.unpack_from("<QI", fields)
                node.frames.append((payload_pos, payload_size, ts, number, node.mode()))

    def stream(self, ntype: int) -> Optional[_Node]:
        return next((n for n in self.nodes.values() if n.type == ntype and n.frames), None) or \
            next((n for n in self.nodes.values() if n.type == ntype), None)

    def payload(self, pos: int, size: int) -> bytes:
        self._f.seek(pos)
        data = self._f.read(size)
        if len(data) != size:
            raise FrameError(f"frame at byte {pos} is cut short")
        return data

    def decode(self, node: _Node, i: int) -> np.ndarray:
        """Frame i of a node: uint16 (H, W) for depth, uint8 (H, W, 3) RGB for colour."""
        pos, size, _, _, (w, h, _, fmt, _) = node.frames[i]
        check_pixels(w, h, self.limits, f"{self.path}: {node.name} frame {i}")
        check_record_bytes(size, self.limits, f"{self.path}: {node.name} frame {i}")
        data = self.payload(pos, size)
        codec = node.codec
        if node.type == NODE_DEPTH or fmt in (DEPTH_1_MM, DEPTH_100_UM, GRAY16):
            if codec == "16zT":
                px = decode_16z(data, embedded_table=True, expected=w * h)
            elif codec == "16zP":
                px = decode_16z(data, expected=w * h)
            elif codec in ("NONE", ""):
                px = np.frombuffer(data, dtype="<u2")
            else:
                raise FrameError(f"depth codec {codec!r} is not supported")
            if px.size != w * h:
                raise FrameError(f"depth frame has {px.size} pixels, expected {w}x{h}")
            return px.reshape(h, w)
        if codec == "JPEG" or fmt == JPEG:
            check_image_bytes(data, self.limits, f"{self.path}: {node.name} frame {i}")
            bgr = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
            if bgr is None:
                raise FrameError("JPEG colour frame does not decode")
            return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
        if codec not in ("NONE", ""):
            raise FrameError(f"colour codec {codec!r} is not supported")
        raw = np.frombuffer(data, dtype=np.uint8)
        if fmt == RGB888 and raw.size >= w * h * 3:
            return raw[: w * h * 3].reshape(h, w, 3).copy()
        if fmt == GRAY8 and raw.size >= w * h:
            return np.repeat(raw[: w * h].reshape(h, w, 1), 3, axis=2)
        if fmt == GRAY16 and raw.size >= w * h * 2:
            g = (raw[: w * h * 2].view("<u2").reshape(h, w) >> 8).astype(np.uint8)
            return np.repeat(g[:, :, None], 3, axis=2)
        if fmt in (YUV422, YUYV) and raw.size >= w * h * 2:
            code = cv2.COLOR_YUV2RGB_UYVY if fmt == YUV422 else cv2.COLOR_YUV2RGB_YUY2
            return cv2.cvtColor(raw[: w * h * 2].reshape(h, w, 2), code)
        raise FrameError(f"colour frame of {raw.size} bytes does not fit pixel format {fmt} at {w}x{h}")


class OniFileSource(IndexedFrameSource):
    """Frames of an .oni recording: depth frames in order, each with the colour frame nearest in time."""

    skip_errors = (FrameError, ValueError, OSError)  # a damaged record decodes to bad sizes or short reads

    def __init__(self, path: Path, *, realtime: bool = False) -> None:
        super().__init__()
        self.uri = str(path)
        self.kind, self.realtime = "oni", realtime
        self._oni = OniFile(Path(path))
        try:
            self._setup()
        except Exception:
            self._oni.close()
            raise

    def _setup(self) -> None:
        oni = self._oni
        d, c = oni.stream(NODE_DEPTH), oni.stream(NODE_IMAGE)
        if d is None or c is None:
            raise SourceError(f"{self.uri}: needs both a depth and a colour stream (has "
                              f"{', '.join(n.name for n in oni.nodes.values()) or 'none'})")
        if not d.frames or not c.frames:
            why = f"; {oni.truncated}" if oni.truncated else ""
            raise SourceError(f"{self.uri}: the recording holds no complete depth and colour frames{why}")
        self._d, self._c = d, c
        self._c_ts = np.array([fr[2] for fr in c.frames], dtype=np.int64)
        d_ts = np.array([fr[2] for fr in d.frames], dtype=np.int64)
        # a frame is a depth frame with a colour frame within 3/4 of a frame period (the recorder starts and
        # stops the streams independently, so either may hold one frame more than the other)
        fps = d.frames[0][4][2] or c.frames[0][4][2] or 30
        near = np.array([abs(int(self._c_ts[self._nearest(ts)]) - int(ts)) for ts in d_ts], dtype=np.int64)
        self._d_idx = np.flatnonzero(near < 0.75e6 / fps)
        self._d_ts = d_ts[self._d_idx]
        self.frame_count = int(self._d_idx.size)
        if not self.frame_count:
            raise SourceError(f"{self.uri}: no depth frame has a colour frame at the same time")
        missing = max(d.declared_frames - len(d.frames), 0)
        if oni.truncated:
            for i in range(self.frame_count, self.frame_count + missing):
                self.skipped.append((i, oni.truncated))  # on_skip is not set yet while the file opens
            log.warning("%s: %s; playing the %d frames before the cut", self.uri, oni.truncated, self.frame_count)
        w, h, fps, _, _ = c.frames[0][4]
        self.fps = float(fps or d.frames[0][4][2] or 30)
        fov = c.props.get("xnFOV") or d.props.get("xnFOV")
        if fov and fov[0] > 0 and fov[1] > 0:
            self.intrinsics = Intrinsics.from_fov(w, h, float(np.degrees(fov[0])), float(np.degrees(fov[1])))
            self.note = "intrinsics from the recorded field of view; read by HPT4M's own ONI reader"
        else:
            self.intrinsics = Intrinsics.from_fov(w, h, 58.0, 45.0)
            self.note = "recording has no field of view: assuming PrimeSense 58x45 deg; read by HPT4M's own ONI reader"
        self.registered = False

    def _nearest(self, ts: int) -> int:
        j = int(np.searchsorted(self._c_ts, ts))
        if j >= self._c_ts.size or (j > 0 and ts - self._c_ts[j - 1] <= self._c_ts[j] - ts):
            j -= 1
        return max(j, 0)

    def color_index(self, i: int) -> int:
        """Index (in the colour stream) of the colour frame of frame i."""
        return self._nearest(int(self._d_ts[i]))

    def depth_mm(self, i: int) -> np.ndarray:
        """Raw depth of frame i as stored (uint16; millimetres for DEPTH_1_MM)."""
        return self._oni.decode(self._d, int(self._d_idx[i]))

    def load(self, i: int) -> Frame:
        raw = self.depth_mm(i)
        scale = np.float32(10000.0 if self._d.frames[int(self._d_idx[i])][4][3] == DEPTH_100_UM else 1000.0)
        depth = raw.astype(np.float32) / scale
        color = self._oni.decode(self._c, self.color_index(i))
        if depth.shape != color.shape[:2]:
            depth = cv2.resize(depth, (color.shape[1], color.shape[0]), interpolation=cv2.INTER_NEAREST)
        return Frame(color=color, depth=depth, intrinsics=self.intrinsics, timestamp=float(self._d_ts[i]) * 1e-6,
                     index=i, registered=self.registered)

    def _close(self) -> None:
        self._oni.close()

    def info(self) -> dict:
        d = super().info()
        d["note"] = self.note
        d["codecs"] = {"depth": self._d.codec, "colour": self._c.codec}
        if self._oni.truncated:
            d["truncated"] = self._oni.truncated
            d["frames_lost"] = len(self.skipped)
        return d
