"""The simulator as a frame source: `synthetic:NAME` (configs/scenes/NAME.yaml) or a scene file path.

Options: width, height (resample the camera, e.g. 320x240), sensor (a partial mapping of the scene's
sensor section, e.g. {"iris": {"enabled": True}}), scene (a partial mapping of any scene keys),
realtime (pace reads to 30 fps). Frames carry ground truth; the source is seekable.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Optional

from ..errors import SceneError, SourceError
from ..types import Frame
from .base import FrameSource

_OPTIONS = ("width", "height", "sensor", "scene", "realtime")


class SyntheticSource(FrameSource):
    """Frames rendered by hpt4m.sim.Simulator from a scene file."""

    kind = "synthetic"
    seekable = True
    has_truth = True

    def __init__(self, scene: str, *, width: Optional[int] = None, height: Optional[int] = None,
                 sensor: Optional[dict] = None, overrides: Optional[dict] = None, realtime: bool = False):
        super().__init__()
        from ..sim import Simulator, load_scene

        over = dict(overrides or {})
        if sensor:
            over["sensor"] = {**over.get("sensor", {}), **sensor}
        self.scene = load_scene(scene, overrides=over or None)
        try:
            self.sim = Simulator(self.scene, width=width, height=height)
        except (ValueError, TypeError, IndexError, KeyError, RuntimeError, ZeroDivisionError) as e:
            # a value the scene's checks let through but the geometry cannot use (a degenerate size, say)
            raise SceneError(f"{scene}: the scene cannot be built ({type(e).__name__}: {e}); check its sizes and "
                             "lists against configs/scenes/*.yaml") from None
        self.uri = scene if str(scene).endswith((".yaml", ".yml")) else f"synthetic:{scene}"
        self.intrinsics = self.sim.intrinsics
        self.fps = self.sim.fps
        self.frame_count = self.sim.frame_count
        self.realtime = realtime
        self._next = 0

    def _read(self) -> Optional[Frame]:
        if self._next >= self.frame_count:
            return None
        f = self.sim.frame(self._next)
        self._next += 1
        return f

    def _seek(self, index: int) -> None:
        self._next = index

    def info(self) -> dict:
        d = super().info()
        d["scene"] = self.scene.name
        d["duration_s"] = round(self.scene.trajectory.duration, 3)
        d["objects"] = len(self.scene.objects)
        return d


def _check_options(uri: str, options: dict) -> dict:
    for k in ("color_topic", "depth_topic"):
        options.pop(k, None)  # meaningful for bags only; the CLI may pass them to any source
    bad = [k for k in options if k not in _OPTIONS]
    if bad:
        raise SourceError(f"{uri}: the synthetic source takes no option {', '.join(bad)}; allowed: {', '.join(_OPTIONS)}")
    opts = dict(options)
    if "scene" in opts:
        opts["overrides"] = opts.pop("scene")
    return opts


def open_synthetic(name: str, **options: Any) -> SyntheticSource:
    return SyntheticSource(name, **_check_options(f"synthetic:{name}", options))


def open_scene_file(path: Path, **options: Any) -> SyntheticSource:
    return SyntheticSource(str(path), **_check_options(str(path), options))


def _is_scene_file(path: Path) -> bool:
    if not (path.is_file() and path.suffix in (".yaml", ".yml")):
        return False
    try:
        head = path.read_text(errors="replace")[:20000]
    except OSError:
        return False
    return any(line.startswith(("trajectory:", "subject:", "objects:", "furniture:")) for line in head.splitlines())
