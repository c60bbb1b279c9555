"""summary.json: the run in one object (frames, pose rate, map size, mean stage timings, last ROIs, files, OOIs,
and frames_skipped: each frame the source dropped, as {"index", "reason"}).

Closed after every other exporter, so that its "files" lists what each of them wrote.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Union

from . import register_exporter
from .base import ExportContext, Exporter
from .frames_csv import TIMING_STAGES


def write_json(path: Union[str, Path], doc: Any, *, end: str = "\n") -> Path:
    """`doc` as indented JSON (numpy scalars and the like as floats)."""
    Path(path).write_text(json.dumps(doc, indent=2, default=float) + end)
    return Path(path)


@register_exporter
class SummaryJsonExporter(Exporter):
    name = "summary"
    closes_last = True

    def __init__(self, ctx: ExportContext) -> None:
        super().__init__(ctx)
        self.frames, self.poses, self._last = 0, 0, None
        self.total_ms = {k: 0.0 for k in TIMING_STAGES}

    def write(self, result) -> None:
        self.frames += 1
        self.poses += result.pose is not None
        for k in TIMING_STAGES:
            self.total_ms[k] += result.timings_ms.get(k, 0.0)
        self._last = result

    def close(self, summary: dict) -> list[str]:
        n = max(self.frames, 1)
        _, heat, _ = self.ctx.engine.thermal.voxels(min_heat=-1.0)
        rois = self._last.rois if self._last is not None else []
        doc = {"source": self.ctx.source, "frames": self.frames, "pose_rate": self.poses / n, "voxels": int(len(heat)),
               "warm_voxels": int((heat > 0).sum()), "max_heat": float(heat.max()) if len(heat) else 0.0,
               "mean_ms": {k: v / n for k, v in self.total_ms.items()},
               "rois_last_frame": [{"box": list(r.box), "total_heat": r.total_heat, "n_voxels": r.n_voxels,
                                    "centroid_world": [float(x) for x in r.centroid_world]} for r in rois],
               "frames_skipped": [{"index": int(i), "reason": str(why)} for i, why in self.ctx.frames_skipped]}
        doc.update(summary)  # "files" and whatever the other exporters added
        ooi = self._ooi_summary()
        if ooi is not None:
            doc["ooi"] = ooi
        summary.clear()
        summary.update(doc)  # the caller sees what was written
        write_json(self.ctx.out_dir / self.ctx.file_name("summary.json"), doc, end="")
        return []  # summary.json is not in its own files list

    def _ooi_summary(self) -> dict | None:
        stage = self.ctx.ooi_stage()
        if stage is None:
            return None
        omap = stage.map
        return {"ooi_type": omap.ooi_type, "evidence": {c: e.to_dict() for c, e in omap.evidence.items()},
                "discovered": f"{sum(i.discovered_at is not None for i in omap.instances)}/{len(omap.instances)}",
                "alert": omap.alert, "events": len(omap.events)}
