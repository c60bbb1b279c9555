"""The trial report's "Saliency of the map" section: the saliency figures of `hpt4m eval thermal`, when the run
folder holds them (`hpt4m eval thermal SOURCE --json RUN_DIR/thermal_eval.json`)."""

from __future__ import annotations

import html

from ..metrics.saliency import HIGHER_IS_BETTER, METRICS
from ..metrics.trial import Trial
from .target_section import load

THERMAL_EVAL_FILE = "thermal_eval.json"


def section(trial: Trial) -> str:
    """<h2> and a table (one row per occlusion option and mode, then the centre prior), or how to make it (a
    simulated trial's: the figures need the true gaze)."""
    h = "<h2>Saliency of the map</h2>"
    res = load(trial, THERMAL_EVAL_FILE)
    sal = (res or {}).get("saliency")
    if not sal:
        src = html.escape(str(trial.meta.get("source") or "SOURCE"))
        how = f"<code>hpt4m eval thermal {src} --json {html.escape(str(trial.run_dir / THERMAL_EVAL_FILE))}</code>"
        return h + f"<p>No saliency figures in this run folder: run {how} to add them.</p>"
    f = lambda v: "–" if v is None else f"{v:.3f}"
    head = "<tr><th>map</th>" + "".join(f"<th>{k}{'' if HIGHER_IS_BETTER[k] else ' (lower better)'}</th>"
                                       for k in METRICS) + "</tr>"
    rows = [(f"{occ} / {mode}", v) for occ, d in sal["maps"].items() for mode, v in d.items()]
    rows.append(("centre prior (no tracking)", sal["centre_prior"]))
    body = "".join(f"<tr><td class=l>{html.escape(n)}</td>" + "".join(f"<td>{f(v.get(k))}</td>" for k in METRICS)
                   + "</tr>" for n, v in rows)
    return (h + f"<p>The map's heat in the camera's view against the true fixations of the last "
            f"{sal['window_s']:.1f} s, blurred by the gaze envelope's angle ({sal['samples']} frames scored, "
            f"{html.escape(str(res.get('pose', '')))} pose; pysaliency's definitions).</p><table>{head}{body}</table>")
