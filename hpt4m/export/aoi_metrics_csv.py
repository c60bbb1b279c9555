"""aoi_metrics.csv: per instance (area of interest) fixation metrics with the column names of Pupil Cloud's AOI
metrics export, so that analysis scripts written for Pupil Cloud read ours (hpt4m.metrics.fixations)."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Union

from . import register_exporter
from .base import Exporter

AOI_METRICS_FILE = "aoi_metrics.csv"


def write_aoi_metrics_csv(path: Union[str, Path], rows: list[dict]) -> Path:
    """rows: dicts keyed by PUPIL_AOI_METRICS_COLUMNS; None is an empty cell."""
    from ..metrics.fixations import PUPIL_AOI_METRICS_COLUMNS

    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=PUPIL_AOI_METRICS_COLUMNS, lineterminator="\n", extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: "" if r.get(k) is None else r[k] for k in PUPIL_AOI_METRICS_COLUMNS})
    return Path(path)


@register_exporter
class AoiMetricsCsvExporter(Exporter):
    """Runs after the attention trace (it reads attention.csv and trial.json back); recording id is the run
    folder's name, recording name the source."""

    name = "aoi-metrics"

    def close(self, summary: dict) -> list[str]:
        from ..metrics.fixations import pupil_aoi_metrics
        from ..metrics.trial import load_trial

        trial = load_trial(self.ctx.out_dir, without_summary=True)
        rel = self.ctx.file_name(AOI_METRICS_FILE)
        write_aoi_metrics_csv(self.ctx.out_dir / rel, pupil_aoi_metrics(trial, self.ctx.out_dir.resolve().name, self.ctx.source))
        return [rel]
