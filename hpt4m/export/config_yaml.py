"""config.yaml: the resolved configuration of the run (loads back with --config)."""

from __future__ import annotations

from ..config import save_config
from . import register_exporter
from .base import ExportContext, Exporter


@register_exporter
class ConfigYamlExporter(Exporter):
    """Written when the run starts, so that a run that fails part-way still says how it was configured."""

    name = "config"

    def __init__(self, ctx: ExportContext) -> None:
        super().__init__(ctx)
        self.rel = ctx.file_name("config.yaml")
        save_config(ctx.config, ctx.out_dir / self.rel)

    def close(self, summary: dict) -> list[str]:
        return [self.rel]
