"""report.html: the trial report (hpt4m.report), written from the run folder once every other file is there."""

from __future__ import annotations

from . import register_exporter
from .base import Exporter


@register_exporter
class ReportExporter(Exporter):
    """Closed last, after summary.json, which the report reads; option path (default report.html)."""

    name = "report"
    closes_last = True

    def close(self, summary: dict) -> list[str]:
        from ..report import write_report

        name = self.ctx.file_name("report.html")
        write_report(self.ctx.out_dir, self.ctx.out_dir / name)
        return [name]
