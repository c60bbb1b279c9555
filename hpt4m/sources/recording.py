"""HPT4M's own recording folder: a crash-safe writer and a seekable reader.

Layout of DIR:
  meta.yaml     format version, intrinsics, fps, source, depth encoding (written before the first frame)
  config.yaml   the resolved engine config (hpt4m.config.save_config)
  color/NNNNNN.png    RGB, lossless
  depth/NNNNNN.png    16-bit millimetres, 0 = no return
  index.jsonl   one JSON line per frame {"i", "t", "color", "depth"[, "T_world_camera"]}, appended and flushed
                after the frame's images are on disk, so a cut recording holds every frame before the cut
  truth.jsonl   per-frame ground truth {"i", "truth"} (hpt4m.types.truth_to_dict), when the source has it

Depth is a 16-bit PNG in mm rather than .npy float32: every real sensor here quantises to 1 mm or coarser, so mm
is lossless for them (simulated depth loses at most 0.5 mm), PNG is ~4x smaller than raw float32, and TUM,
Open3D and ROS tools read it directly. Depth beyond 65.535 m is stored as 0 (no return).
"""

from __future__ import annotations

import json
import logging
import os
import shutil
from pathlib import Path
from typing import Any, Optional, Union

import cv2
import numpy as np
import yaml

from ..config import Config, save_config
from ..errors import FrameError, SourceError
from ..types import Frame, Intrinsics, truth_from_dict, truth_to_dict
from .image_folder import PairedFileSource, checked_intrinsics, decode_depth

log = logging.getLogger(__name__)
FORMAT_VERSION = 1


def depth_to_mm(depth: np.ndarray) -> np.ndarray:
    """(H, W) float32 metres -> (H, W) uint16 mm; out-of-range and non-finite become 0."""
    mm = np.rint(np.nan_to_num(depth, nan=0.0, posinf=0.0, neginf=0.0) * 1000.0)
    mm[(mm < 0) | (mm > 65535)] = 0
    return mm.astype(np.uint16)


class RecordingWriter:
    """Write frames into an HPT4M recording folder as they come; `with RecordingWriter(...) as w: w.write(f)`."""

    def __init__(self, out_dir: Union[str, Path], intrinsics: Intrinsics, config: Optional[Config] = None, *,
                 fps: float = 30.0, source: str = "", registered: bool = True) -> None:
        self.out_dir = Path(out_dir)
        if (self.out_dir / "meta.yaml").exists():
            raise SourceError(f"{self.out_dir}: already holds a recording; choose another --out folder or delete it")
        (self.out_dir / "color").mkdir(parents=True, exist_ok=True)
        (self.out_dir / "depth").mkdir(parents=True, exist_ok=True)
        self.intrinsics = intrinsics
        self.count = 0
        meta = {"format": "hpt4m-recording", "version": FORMAT_VERSION, "source": source, "fps": float(fps),
                "registered": bool(registered), "intrinsics": intrinsics.to_dict(),
                "depth": {"encoding": "png16", "units_per_metre": 1000}, "color": {"encoding": "png", "order": "rgb"}}
        save_config(config if config is not None else Config(), self.out_dir / "config.yaml")
        (self.out_dir / "meta.yaml").write_text(yaml.safe_dump(meta, sort_keys=False))
        self._index = open(self.out_dir / "index.jsonl", "a", encoding="utf-8")
        self._truth = None
        self._failed = False

    def write(self, frame: Frame) -> None:
        """Append one frame (images first, then its index line, flushed). A failed write (a full disk) raises
        SourceError naming the file; the frames before it stay readable (their index lines are complete)."""
        if self._index is None:
            raise SourceError(f"{self.out_dir}: recording is closed")
        try:
            self._write(frame)
        except OSError as e:
            self._failed = True
            raise SourceError(self._failure(e.filename or self.out_dir / "index.jsonl", e.strerror)) from None

    def _failure(self, path: Any, why: Optional[str]) -> str:
        free = shutil.disk_usage(self.out_dir).free
        return (f"{path}: cannot write ({why or 'write failed'}; {free:,} bytes free on its disk); the recording "
                f"holds the {self.count} frames before it")

    def _write(self, frame: Frame) -> None:
        i = self.intrinsics
        if frame.shape != (i.height, i.width):
            raise FrameError(f"frame is {frame.shape[1]}x{frame.shape[0]}, the recording is {i.width}x{i.height}")
        name = f"{self.count:06d}.png"
        for kind, img in (("color", cv2.cvtColor(frame.color, cv2.COLOR_RGB2BGR)), ("depth", depth_to_mm(frame.depth))):
            # imwrite says only False (OpenCV does not raise on a full disk): encode here, write with Python's errno
            ok, png = cv2.imencode(".png", img)
            if not ok:
                raise FrameError(f"cannot encode the {kind} image of frame {frame.index} as PNG")
            path = self.out_dir / kind / name
            try:
                path.write_bytes(png.tobytes())
            except OSError as e:
                raise OSError(e.errno, e.strerror, str(path)) from None  # a failed write() names no file
        if frame.truth is not None:
            if self._truth is None:
                self._truth = open(self.out_dir / "truth.jsonl", "a", encoding="utf-8")
            self._truth.write(json.dumps({"i": self.count, "truth": truth_to_dict(frame.truth)}) + "\n")
            self._truth.flush()
        entry: dict[str, Any] = {"i": self.count, "t": float(frame.timestamp), "color": f"color/{name}", "depth": f"depth/{name}"}
        if frame.T_world_camera is not None:
            entry["T_world_camera"] = np.asarray(frame.T_world_camera).tolist()
        # the index line is the commit point: a frame exists once its line is complete
        self._index.write(json.dumps(entry) + "\n")
        self._index.flush()
        self.count += 1

    def close(self) -> None:
        """Flush and close; after a failed write the files are closed quietly (the error was raised then)."""
        error = None
        for f in (self._index, self._truth):
            if f is None:
                continue
            try:
                f.flush()
                os.fsync(f.fileno())
            except OSError as e:
                error = error or e
            finally:
                try:
                    f.close()
                except OSError as e:  # the buffer's last write
                    error = error or e
        self._index = self._truth = None
        if error is not None and not self._failed:
            self._failed = True
            raise SourceError(self._failure(self.out_dir / "index.jsonl", error.strerror))

    def __enter__(self) -> "RecordingWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class RecordingSource(PairedFileSource):
    """Playback of an HPT4M recording; frames carry ground truth and camera poses when recorded."""

    kind = "recording"

    def __init__(self, path: Path, realtime: bool = False) -> None:
        try:
            meta = yaml.safe_load((path / "meta.yaml").read_text(encoding="utf-8"))
            if not isinstance(meta, dict):
                raise TypeError(f"a {type(meta).__name__}, not a mapping")
            intr = checked_intrinsics(meta.get("intrinsics"), f"{path / 'meta.yaml'}: intrinsics")
            fps = meta.get("fps", 30.0)
            if isinstance(fps, bool) or not isinstance(fps, (int, float)) or not 0 < fps < 10_000:
                raise TypeError(f"fps {fps!r} is not a positive number")
        except (yaml.YAMLError, UnicodeDecodeError, TypeError) as e:
            raise SourceError(f"{path / 'meta.yaml'}: corrupt recording metadata ({e}); "
                              "it should hold intrinsics width/height/fx/fy/cx/cy and fps") from None
        self.meta = meta
        entries, self._extra = [], []
        lines = (path / "index.jsonl").read_text(encoding="utf-8", errors="replace").split("\n") \
            if (path / "index.jsonl").exists() else []
        cut = 0
        for n, line in enumerate(lines):
            if not line.strip():
                continue
            try:
                e = _index_entry(json.loads(line))
                entries.append((e["t"], path / e["color"], path / e["depth"]))
                self._extra.append(e)
            except (json.JSONDecodeError, KeyError, TypeError, ValueError):
                cut += 1
                log.warning("%s: index line %d is incomplete or corrupt (recording cut off?); ignoring it", path, n + 1)
        if not entries:
            raise SourceError(f"{path}: recording has no complete frames (index.jsonl empty or missing)")
        truth: dict[int, dict] = {}
        tp = path / "truth.jsonl"
        if tp.exists():
            for line in tp.read_text(encoding="utf-8", errors="replace").split("\n"):
                try:
                    d = json.loads(line)
                    truth[int(d["i"])] = d["truth"]
                except (json.JSONDecodeError, KeyError, TypeError, ValueError):
                    continue
        self._truth = truth
        super().__init__(str(path), entries, intr, depth_decoder=lambda raw: decode_depth(raw, "mm"),
                         fps=float(fps), realtime=realtime,
                         note=f"recorded from {meta.get('source', '?')}" + (f"; {cut} cut index line(s) ignored" if cut else ""))
        self.registered = bool(meta.get("registered", True))
        self.has_truth = bool(truth)

    def load(self, i: int) -> Frame:
        f = super().load(i)
        e = self._extra[i]
        f.index = int(e.get("i", i))
        if "T_world_camera" in e:
            f.T_world_camera = np.asarray(e["T_world_camera"], dtype=np.float64)
        if f.index in self._truth:
            try:
                f.truth = truth_from_dict(self._truth[f.index])
            except (KeyError, TypeError, ValueError, AttributeError) as e:
                raise FrameError(f"{self.uri}: truth.jsonl's entry of frame {f.index} is corrupt ({e!r})") from None
        return f


def _index_entry(e: Any) -> dict:
    """One index.jsonl line checked (ValueError/TypeError/KeyError when it is not a whole, sane entry): i a whole
    number, t finite seconds, colour and depth files inside the recording, T_world_camera a finite 4x4."""
    if not isinstance(e, dict):
        raise TypeError("an index line is a JSON object")
    t = e["t"]
    if isinstance(t, bool) or not isinstance(t, (int, float)) or not np.isfinite(t):
        raise ValueError(f"t {t!r}")
    i = e.get("i", 0)
    if isinstance(i, bool) or not isinstance(i, int) or i < 0:
        raise ValueError(f"i {i!r}")
    for k in ("color", "depth"):
        rel = e[k]
        if not isinstance(rel, str) or not rel or Path(rel).is_absolute() or ".." in Path(rel).parts or "\0" in rel:
            raise ValueError(f"{k} {rel!r}")
    if "T_world_camera" in e:
        T = np.asarray(e["T_world_camera"], dtype=np.float64)
        if T.shape != (4, 4) or not np.all(np.isfinite(T)):
            raise ValueError("T_world_camera is not a finite 4x4")
    return dict(e, t=float(t))


def probe_recording(path: Path) -> bool:
    return path.is_dir() and (path / "meta.yaml").is_file()


def open_recording(path: Path, **options: Any) -> RecordingSource:
    realtime = bool(options.pop("realtime", False))
    if options:
        raise SourceError(f"{path}: unknown option(s) for an HPT4M recording: {', '.join(options)}")
    return RecordingSource(path, realtime=realtime)
