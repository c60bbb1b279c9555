"""`process --mcap OUT.mcap`: the trial as an MCAP file with Foxglove's well-known schemas (foxglove-sdk).

The topics and messages are hpt4m.export.foxglove_messages' (the live Foxglove bridge publishes the same):
/camera/image, /camera/calibration, /tf, /cloud, /thermal (VoxelGrid), /gaze, /ooi, /events. Log times and header
stamps are the source's timestamps; /cloud and /thermal at `cloud_hz` / `thermal_hz`, /ooi at `scene_hz`.
"""

from __future__ import annotations

from typing import Any

from . import register_exporter
from .base import Exporter
from .foxglove_messages import FoxgloveMessages, foxglove_modules, ooi_boxes, open_channels


@register_exporter
class McapExporter(Exporter):
    """Writes one MCAP file; options: path (default trial.mcap, relative to the run folder), cloud_hz (2),
    thermal_hz (2), scene_hz (5)."""

    name = "mcap"

    def __init__(self, ctx) -> None:
        super().__init__(ctx)
        fg, _ = foxglove_modules()
        self.path = ctx.out_dir / ctx.file_name("trial.mcap")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        o = ctx.options
        self.mapping = FoxgloveMessages(box_size=2.0 * float(ctx.config.ooi.current_radius),
                                        cloud_hz=float(o.get("cloud_hz", 2.0)), thermal_hz=float(o.get("thermal_hz", 2.0)),
                                        scene_hz=float(o.get("scene_hz", 5.0)))
        self._fg_ctx = fg.Context()  # its own context: nothing else logged in this process lands in the file
        self._writer = fg.open_mcap(str(self.path), allow_overwrite=True, context=self._fg_ctx)
        self.channels = open_channels(self._fg_ctx)
        self.counts: dict[str, int] = {}
        self._closed = False

    def write(self, result: Any) -> None:
        t_ns = int(round(float(result.frame.timestamp) * 1e9))
        stage = getattr(self.ctx.engine, "ooi", None)
        instances = ooi_boxes(stage.map.instances_all) if hasattr(stage, "map") else None
        for topic, msg in self.mapping.messages(result, instances=instances, voxel_size=self.ctx.config.thermal.voxel_size):
            self.channels[topic].log(msg, log_time=t_ns)
            self.counts[topic] = self.counts.get(topic, 0) + 1

    def abort(self) -> None:
        if not self._closed:
            self._closed = True
            self._writer.close()

    def close(self, summary: dict) -> list[str]:
        if self._closed:
            return []
        self._closed = True
        self._writer.close()
        if summary:
            summary["mcap"] = {"path": str(self.path), "messages": dict(self.counts)}
        try:
            return [str(self.path.resolve().relative_to(self.ctx.out_dir.resolve()))]
        except ValueError:
            return [str(self.path)]
