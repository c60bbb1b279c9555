"""events.jsonl: the OOI map's events (type found, discoveries, alerts), one JSON object a line."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Iterable, Union

from . import register_exporter
from .base import Exporter


def event_dict(event: Any) -> dict:
    """An event as a plain dict: typed events give to_dict(), older ones already are dicts."""
    return event.to_dict() if hasattr(event, "to_dict") else dict(event)


def write_events_jsonl(path: Union[str, Path], events: Iterable[Any]) -> Path:
    Path(path).write_text("".join(json.dumps(event_dict(e), default=float) + "\n" for e in events))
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
