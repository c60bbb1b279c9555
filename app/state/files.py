"""What the workbench names and may open: snapshot and crop names, the source picker (files are written by hpt4m.export)."""

from __future__ import annotations

import re
import time
from pathlib import Path
from typing import Optional


from hpt4m.errors import ConfigError


def working_path(path: str | Path) -> Path:
    """A configured folder or file: absolute, or relative to the working folder (~ expanded)."""
    p = Path(path).expanduser()
    return p if p.is_absolute() else Path.cwd() / p


def timestamped_name(prefix: str, now: Optional[float] = None) -> str:
    """prefix-YYYYmmdd-HHMMSS-mmm, a folder name that sorts by time."""
    now = time.time() if now is None else now
    return f"{prefix}-{time.strftime('%Y%m%d-%H%M%S', time.localtime(now))}-{int(now * 1000) % 1000:03d}"


def safe_class_name(name: str) -> str:
    """A class name usable as a folder name (training crops DIR/CLASS/*.png); raises ConfigError if empty."""
    if not isinstance(name, str):
        raise ConfigError(f"class name {name!r}: expected text")
    clean = re.sub(r"[^A-Za-z0-9_-]+", "_", name.strip()).strip("_")
    if not clean:
        raise ConfigError(f"class name {name!r}: use letters, digits, '_' or '-'")
    return clean


def model_choices(*folders: str | Path) -> list[str]:
    """The .onnx classifiers the Model dropdown offers: every *.onnx directly in, or one level under, each folder
    (static/models, server.models_dir, server.output_dir), as absolute paths, each once, in folder order."""
    out: list[str] = []
    for folder in folders:
        d = Path(folder)
        if d.is_dir():
            for p in sorted(d.glob("*.onnx")) + sorted(d.glob("*/*.onnx")):
                if str(p.resolve()) not in out:
                    out.append(str(p.resolve()))
    return out


def source_choices(scenes: list[str], scenes_dir: str | Path, recordings_dir: str | Path) -> list[str]:
    """What the browser's source picker may open: configured scenes that exist (none configured: every scene in
    scenes_dir), and recordings (folders with meta.yaml) directly inside the configured recordings folder.
    Nothing else is ever opened from the browser."""
    names = scenes or sorted(p.stem for p in Path(scenes_dir).glob("*.yaml"))
    out = [f"synthetic:{s}" for s in names if (Path(scenes_dir) / f"{s}.yaml").is_file()]
    rec = Path(recordings_dir)
    if rec.is_dir():
        out += [str(p) for p in sorted(rec.iterdir()) if (p / "meta.yaml").is_file()]
    return out
