"""The trial report's "3D attention target" section: `hpt4m eval target`'s figures, when the run folder holds them.

The trace of a run does not hold the truly fixated point, so the report reads what `hpt4m eval target SOURCE --json
RUN_DIR/target.json` wrote beside the run (same source, same configuration) and says how to make it when it is not
there.
"""

from __future__ import annotations

import html
import json
from typing import Optional

from ..metrics.target import ANCHOR
from ..metrics.trial import Trial, optional_file

TARGET_FILE = "target.json"
ROWS = (("gaze_hit", "gaze's first surface"), ("roi", "attended ROI's centre"))  # the headline first


def _f(v, k: float = 1.0, d: int = 1) -> str:
    return "–" if v is None else f"{v * k:.{d}f}"


def load(trial: Trial, name: str) -> Optional[dict]:
    """The run folder's JSON file `name`, or None when it is not there (or not JSON)."""
    p = optional_file(trial, name)
    if p is None:
        return None
    try:
        return json.loads(p.read_text())
    except json.JSONDecodeError:
        return None


def section(trial: Trial) -> str:
    """<h2> and its table (one row per pose and predicted point), or a line on how to make it (a simulated trial's:
    the figures need the truly fixated point)."""
    out = ["<h2>3D attention target</h2>"]
    res = load(trial, TARGET_FILE)
    if res is None or "pose" not in res:
        src = html.escape(str(trial.meta.get("source") or "SOURCE"))
        how = f"<code>hpt4m eval target {src} --json {html.escape(str(trial.run_dir / TARGET_FILE))}</code>"
        return out[0] + f"<p>No 3D target figures in this run folder: run {how} to add them.</p>"
    head = ("<tr><th>pose</th><th style=\"text-align:left\">point</th><th>fixation frames</th><th>with a point</th><th>median cm</th>"
            "<th>p90 cm</th><th>within 10 cm</th><th>median °</th><th>p90 °</th></tr>")
    body = []
    for pose, r in res["pose"].items():
        for k, label in ROWS:
            s = r.get(k) or {}
            body.append(f"<tr><td class=l>{html.escape(pose)}</td><td class=l>{label}</td><td>{s.get('frames', 0)}</td>"
                        f"<td>{_f(s.get('coverage'), 100, 0)}%</td><td>{_f(s.get('median_m'), 100)}</td>"
                        f"<td>{_f(s.get('p90_m'), 100)}</td><td>{_f(s.get('within_share'), 100, 0)}%</td>"
                        f"<td>{_f(s.get('median_deg'), 1, 2)}</td><td>{_f(s.get('p90_deg'), 1, 2)}</td></tr>")
    a = res.get("anchor", ANCHOR)
    out += [f"<p>Where HPT4M says the subject attends, on every frame of a fixation, against the truly fixated point "
            f"(tracker {html.escape(str(res.get('tracker', '')))}, occlusion {html.escape(str(res.get('occlusion', '')))}"
            f"). Angles are seen from the true head centre.</p>", f"<table>{head}{''.join(body)}</table>",
            f"<p>For comparison: image-based RGB-D gaze-target estimation reaches {a['distance_m']} m and "
            f"{a['angle_deg']}° ({html.escape(a['source'])}): a different input.</p>"]
    if res.get("note"):
        out.append(f"<p>{html.escape(res['note'])}</p>")
    return "".join(out)
