"""trial.json's "scanpath": the ordered visits, transition matrix, entropies, revisits (hpt4m.metrics.scanpath),
added to trial.json once the attention trace has written it."""

from __future__ import annotations

import json

from . import register_exporter
from .base import Exporter
from .trace import TRIAL_FILE


@register_exporter
class ScanpathJsonExporter(Exporter):
    """Runs after the attention trace, whose trial.json it extends (nothing when the trace did not run)."""

    name = "scanpath"

    def close(self, summary: dict) -> list[str]:
        from ..metrics.scanpath import trial_scanpaths
        from ..metrics.trial import load_trial

        path = self.ctx.out_dir / TRIAL_FILE
        if not path.is_file():
            return []
        trial = load_trial(self.ctx.out_dir, without_summary=True)
        meta = json.loads(path.read_text())
        meta["scanpath"] = trial_scanpaths(trial)
        path.write_text(json.dumps(meta, indent=2, default=float))
        return []  # trial.json is the trace's file
