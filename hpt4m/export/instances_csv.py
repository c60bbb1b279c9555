"""instances.csv: the OOI map's instance table (class, position, state, first-seen / discovery / dwell times)."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Union

from . import register_exporter
from .base import Exporter


def write_instances_csv(path: Union[str, Path], ooi_map: Any) -> Path:
    """The instance table of an OOIMap as CSV (the columns of hpt4m.ooi.instance_map.TABLE_COLUMNS)."""
    ooi_map.to_csv(path)
    return Path(path)


@register_exporter
class InstancesCsvExporter(Exporter):
    """Writes nothing when the engine runs without the OOI stage (ooi.stage: false)."""

    name = "instances"

    def close(self, summary: dict) -> list[str]:
        stage = self.ctx.ooi_stage()
        if stage is None:
            return []
        rel = self.ctx.file_name("instances.csv")
        write_instances_csv(self.ctx.out_dir / rel, stage.map)
        return [rel]
