"""The exporter seam: what an output writer is handed, and what it must provide.

An exporter is built once per run with an ExportContext, sees every FrameResult in order through
write(), and finishes in close(summary), where it writes what needs the whole run and returns the
files it wrote (paths relative to the run folder). close() may add its own keys to the summary.
Register a writer with `register_exporter` (hpt4m/export/__init__.py) under its `name`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

if TYPE_CHECKING:
    from ..config import Config
    from ..engine import Engine
    from ..types import FrameResult


@dataclass
class ExportContext:
    """What every exporter of one run shares."""

    out_dir: Path  # the run folder (exists)
    config: "Config"  # the resolved configuration the run uses
    source: str  # the source URI or path
    fps: float  # the source's frame rate; 0 when it does not say
    engine: "Engine"  # end-of-run state: engine.thermal (the map), engine.ooi (the OOI stage)
    options: dict[str, Any] = field(default_factory=dict)  # this exporter's own options, e.g. {"path": "trial.mcap"}
    # (index, reason) of every frame the source dropped (FrameSource.skipped: the same list, filled as the run goes)
    frames_skipped: list[tuple[int, str]] = field(default_factory=list)

    def file_name(self, default: str) -> str:
        """The file this exporter writes: options["path"] when given, else `default` (relative to out_dir)."""
        return str(self.options.get("path") or default)

    def ooi_stage(self) -> Any:
        """The engine's OOI stage with its pending searches finished, or None when the stage is off."""
        from ..ooi.stage import OOIStage

        stage = getattr(self.engine, "ooi", None)
        if not isinstance(stage, OOIStage):
            return None
        stage.finish()  # idempotent: a second call finds nothing pending
        return stage


class Exporter:
    """Base class of output writers. Subclasses set `name` and override what they need."""

    name: ClassVar[str] = ""
    closes_last: ClassVar[bool] = False  # True for writers that need every other writer's close() (the summary)

    def __init__(self, ctx: ExportContext) -> None:
        self.ctx = ctx

    def write(self, result: "FrameResult") -> None:
        """Called once per processed frame, in order."""

    def close(self, summary: dict) -> list[str]:
        """Called once at the end of the run; returns the files written, relative to ctx.out_dir."""
        return []

    def abort(self) -> None:
        """Called instead of close() when the run fails: release open files (what was written stays)."""
