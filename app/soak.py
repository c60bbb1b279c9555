"""A long session: `serve` on a looping recording with one headless client, changed and sought as an operator
would, sampled over time for what grows (memory, threads, descriptors) or slows (the engine).

`soak(config, source, minutes=N)` starts the workbench exactly as `hpt4m serve` does (127.0.0.1, a free port,
looping), attaches one headless client (hpt4m_app.serving_load.HeadlessClient: viser's protocol decoded in a
process of its own), and then, every `change_every_s`, changes a parameter (the heat rate and the envelope
diameter in turn, as the controller's panel would) and seeks to another frame. Every `sample_every_s` it
records:
- the server process's resident memory (and the tracker's child process's, apart);
- the engine's fps over the window and the frames it fell behind the source's clock (its drops at 1x; windows
  with a seek in them are marked, since a seek moves the clock);
- the process's threads and open file descriptors;
- the warm voxels and the OOI instances of the latest result.
`SoakReport.trends()` fits lines to them after the warm-up: memory growth (MB), the fps slope (fps per hour),
and the spread of threads and descriptors. `scripts/soak.py` runs it and writes the JSON and a plot.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Optional

import numpy as np

from hpt4m.errors import HPT4MError

# what the operator changes, in turn: (parameter path, values it cycles through)
CHANGES = (("thermal.heat_rate", (0.5, 0.8, 0.3)), ("thermal.envelope_diameter", (0.25, 0.35, 0.3)))


@dataclass
class Sample:
    t_s: float  # since the soak started
    rss_mb: float  # the server process
    child_rss_mb: float  # its child processes (the tracker's), together
    engine_fps: float  # frames stepped / s over the window since the previous sample
    dropped: int  # frames the engine fell behind the source's clock in that window
    seek_in_window: bool  # a seek moved the clock in that window (its drops mean nothing)
    threads: int
    fds: int
    warm_voxels: int
    instances: int
    frame: int  # the source frame on screen


@dataclass
class SoakReport:
    source: str
    minutes: float
    warmup_min: float
    samples: list[Sample] = field(default_factory=list)
    actions: list[str] = field(default_factory=list)  # what the operator did, with its time
    client_error: str = ""

    def _after_warmup(self) -> list[Sample]:
        return [s for s in self.samples if s.t_s >= 60 * self.warmup_min]

    def trends(self) -> dict:
        """Growth and slopes after the warm-up: memory growth in MB (the fitted line's rise over the window, and
        the last minus the first sample), the fps slope in fps per hour, drops per window, and the spread (max -
        min) of threads and descriptors. Empty when fewer than 3 samples are past the warm-up."""
        s = self._after_warmup()
        if len(s) < 3:
            return {}
        t = np.array([x.t_s for x in s]) / 3600.0  # hours
        span_h = float(t[-1] - t[0])

        def fit(values) -> float:  # slope per hour of a least-squares line
            return float(np.polyfit(t, np.asarray(values, dtype=float), 1)[0])

        rss = [x.rss_mb + x.child_rss_mb for x in s]
        steady = [x for x in s if not x.seek_in_window]
        return {
            "samples": len(s),
            "window_min": round(60 * span_h, 2),
            "memory_growth_mb_fit": round(fit(rss) * span_h, 1),
            "memory_growth_mb_last_first": round(rss[-1] - rss[0], 1),
            "memory_mb_first_last": [round(rss[0], 1), round(rss[-1], 1)],
            "fps_mean": round(float(np.mean([x.engine_fps for x in steady])) if steady else 0.0, 2),
            "fps_slope_per_hour": round(fit([x.engine_fps for x in s]), 2),
            "dropped_per_window_mean": round(float(np.mean([x.dropped for x in steady])) if steady else 0.0, 2),
            "threads_min_max": [min(x.threads for x in s), max(x.threads for x in s)],
            "fds_min_max": [min(x.fds for x in s), max(x.fds for x in s)],
            "warm_voxels_min_max": [min(x.warm_voxels for x in s), max(x.warm_voxels for x in s)],
            "instances_max": max(x.instances for x in s),
        }

    def to_dict(self) -> dict:
        return {"source": self.source, "minutes": self.minutes, "warmup_min": self.warmup_min,
                "trends": self.trends(), "actions": self.actions, "client_error": self.client_error,
                "samples": [asdict(s) for s in self.samples]}


def _memory(proc: Any) -> tuple[float, float]:
    """(the process's RSS, its children's RSS together), MB."""
    import psutil

    own = proc.memory_info().rss / 1e6
    kids = 0.0
    for c in proc.children(recursive=True):
        try:
            kids += c.memory_info().rss / 1e6
        except psutil.NoSuchProcess:  # a child that ended between listing and reading
            pass
    return own, kids


def soak(config: Any, source: Any, *, minutes: float, sample_every_s: float = 10.0, change_every_s: float = 60.0,
         warmup_min: float = 5.0, log: Optional[Any] = None) -> SoakReport:
    """Serve `source` (URI or FrameSource, looped) for `minutes` with one headless client; see the module."""
    import psutil

    from hpt4m_app.serving_load import HeadlessClient
    from hpt4m_app.workbench import Workbench

    wb = Workbench(config, source, host="127.0.0.1", port=0, loop=True).start()
    client = None
    report = SoakReport(source=str(wb.session.source_uri), minutes=minutes, warmup_min=warmup_min)
    proc = psutil.Process(os.getpid())
    rng = np.random.default_rng(0)
    say = log or (lambda line: None)
    try:
        client = HeadlessClient(wb.url, wb.scene.cloud.name)
        client.start()
        if not client.wait_receiving(300.0):
            raise HPT4MError(f"soak: the headless client received nothing ({client.stats.error or 'no error'})")
        session = wb.session
        t0 = time.monotonic()
        end = t0 + 60.0 * minutes
        next_change = t0 + change_every_s
        n_change = 0
        last_t, last_frames, seek_since_sample = t0, session.frames_processed, False
        while True:
            now = time.monotonic()
            if now >= end:
                break
            if now >= next_change:
                path, values = CHANGES[n_change % len(CHANGES)]
                value = values[(n_change // len(CHANGES)) % len(values)]
                err = session.set_param(path, value, who="soak", label=path)
                count = session.source.frame_count or 0
                target = int(rng.integers(0, count)) if count > 1 else 0
                session.seek(target, who="soak")
                seek_since_sample = True
                report.actions.append(f"{now - t0:.0f} s: {path} = {value}{' (' + err + ')' if err else ''}; "
                                      f"seek to frame {target + 1}")
                n_change += 1
                next_change += change_every_s
            time.sleep(max(0.0, min(sample_every_s - (time.monotonic() - last_t), next_change - time.monotonic(),
                                    end - time.monotonic())))
            now = time.monotonic()
            if now - last_t < sample_every_s - 1e-3 and now < end:
                continue
            frames = session.frames_processed
            dt = now - last_t
            pb = session.playback
            due = float(pb.fps) * pb.speed * dt
            latest = session.latest
            res = latest.result if latest is not None else None
            own, kids = _memory(proc)
            s = Sample(t_s=round(now - t0, 2), rss_mb=round(own, 1), child_rss_mb=round(kids, 1),
                       engine_fps=round((frames - last_frames) / dt, 2),
                       dropped=max(0, int(round(due - (frames - last_frames)))), seek_in_window=seek_since_sample,
                       threads=proc.num_threads(), fds=proc.num_fds(),
                       warm_voxels=int(len(res.voxel_centres)) if res is not None else 0,
                       instances=len(res.ooi.instances) if res is not None and res.ooi is not None else 0,
                       frame=(latest.frame.index + 1) if latest is not None else 0)
            report.samples.append(s)
            say(f"{s.t_s / 60:6.1f} min  rss {s.rss_mb:7.1f} MB (+{s.child_rss_mb:.0f} child)  "
                f"{s.engine_fps:5.1f} fps  dropped {s.dropped:3d}  threads {s.threads}  fds {s.fds}  "
                f"warm {s.warm_voxels}  instances {s.instances}")
            last_t, last_frames, seek_since_sample = now, frames, False
        return report
    finally:
        if client is not None:
            stats = client.stop()
            report.client_error = stats.error
        wb.stop()


def plot(report: SoakReport, out: Path) -> None:
    """Memory, fps and drops, threads and descriptors, warm voxels and instances over time, one panel each."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = report.samples
    t = [x.t_s / 60 for x in s]
    fig, ax = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    ax[0].plot(t, [x.rss_mb for x in s], label="server process")
    ax[0].plot(t, [x.rss_mb + x.child_rss_mb for x in s], label="with the tracker's process")
    ax[0].set_ylabel("resident memory (MB)")
    ax[1].plot(t, [x.engine_fps for x in s], label="engine fps")
    ax[1].plot(t, [x.dropped for x in s], label="frames dropped in the window", alpha=0.7)
    ax[1].set_ylabel("fps / frames")
    ax[2].plot(t, [x.threads for x in s], label="threads")
    ax[2].plot(t, [x.fds for x in s], label="open descriptors")
    ax[2].set_ylabel("count")
    ax[3].plot(t, [x.warm_voxels for x in s], label="warm voxels")
    ax3b = ax[3].twinx()
    ax3b.plot(t, [x.instances for x in s], color="tab:red", label="OOI instances")
    ax3b.set_ylabel("instances")
    ax[3].set_ylabel("warm voxels")
    ax[3].set_xlabel("minutes")
    for a in ax:
        a.axvline(report.warmup_min, color="grey", ls=":", lw=1)
        a.legend(loc="upper left", fontsize=8)
    ax3b.legend(loc="upper right", fontsize=8)
    tr = report.trends()
    if tr:
        fig.suptitle(f"soak: {report.source}, {report.minutes:g} min; after {report.warmup_min:g} min: memory "
                     f"{tr['memory_growth_mb_fit']:+.1f} MB, fps slope {tr['fps_slope_per_hour']:+.2f}/h, threads "
                     f"{tr['threads_min_max']}, fds {tr['fds_min_max']}", fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    plt.close(fig)


def write(report: SoakReport, out_dir: Path) -> tuple[Path, Path]:
    """soak.json and soak.png in out_dir."""
    out_dir.mkdir(parents=True, exist_ok=True)
    js, png = out_dir / "soak.json", out_dir / "soak.png"
    js.write_text(json.dumps(report.to_dict(), indent=1))
    plot(report, png)
    return js, png
