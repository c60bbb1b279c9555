"""events.jsonl: the OOI map's events (type found, discoveries, alerts), one JSON object a line."""

from __future__ import annotations

from pathlib import Path
from typing import Iterable, Union

from ..ooi.events import OOIEvent, events_jsonl
from . import register_exporter
from .base import Exporter


def write_events_jsonl(path: Union[str, Path], events: Iterable[OOIEvent]) -> Path:
    Path(path).write_text(events_jsonl(events))
    return Path(path)


@register_exporter
class EventsJsonlExporter(Exporter):
    """Writes nothing when the engine runs without the OOI stage (ooi.stage: false)."""

    name = "events"

    def close(self, summary: dict) -> list[str]:
        stage = self.ctx.ooi_stage()
        if stage is None:
            return []
        rel = self.ctx.file_name("events.jsonl")
        write_events_jsonl(self.ctx.out_dir / rel, stage.map.events)
        return [rel]
