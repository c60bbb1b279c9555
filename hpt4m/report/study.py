"""The study report: one self-contained HTML page comparing the conditions of a `hpt4m batch` folder
(hpt4m.metrics.study): the trials, per metric each condition's summary, the test between them, and a plot of every
trial's value (a dot each, the condition's mean and 95% CI beside them), so a reader sees the spread, not only
the means."""

from __future__ import annotations

import html
import json
from pathlib import Path
from typing import Optional, Sequence, Union

import numpy as np

from ..metrics.study import compare, load_results, scanpath_similarity, trial_table
from . import figures
from .html import CSP, CSS


def _e(x) -> str:
    return html.escape("" if x is None else str(x))


def _f(x, nd: int = 3) -> str:
    if x is None or (isinstance(x, float) and not np.isfinite(x)):
        return "–"
    if isinstance(x, (list, tuple)):
        return "[" + ", ".join(_f(v, nd) for v in x) + "]"
    return f"{x:.{nd}g}" if abs(x) < 1e-3 and x != 0 else f"{x:.{nd}f}" if isinstance(x, float) else _e(x)


def _trials(n: int) -> str:
    return f"{n} trial" + ("" if n == 1 else "s")


def _p(p) -> str:
    """'p < 0.001' or 'p = 0.042'."""
    if p is None:
        return "p –"
    return "p < 0.001" if p < 0.001 else f"p = {p:.3f}"


def metric_svg(m: dict) -> str:
    """Every trial's value as a dot per condition (jittered sideways), the condition's mean as a bar with its
    95% CI (t distribution) when it has two trials or more."""
    from scipy import stats

    plt = figures._plt()
    conds = list(m["conditions"])
    fig, ax = plt.subplots(figsize=(3.2, 2.5))
    rng = np.random.default_rng(0)  # a fixed jitter: the same page for the same study
    for k, c in enumerate(conds):
        vals = np.array([v for _, v in m["conditions"][c]["values"]], dtype=float)
        if not len(vals):
            continue
        ax.scatter(k + rng.uniform(-0.12, 0.12, len(vals)), vals, s=16, alpha=0.75, color=f"C{k % 10}", zorder=3)
        mean = float(vals.mean())
        if len(vals) > 1:
            half = float(stats.t.ppf(0.975, len(vals) - 1) * vals.std(ddof=1) / np.sqrt(len(vals)))
            ax.errorbar(k + 0.3, mean, yerr=half, fmt="o", color="black", capsize=4, markersize=4, zorder=4)
        else:
            ax.plot(k + 0.3, mean, "o", color="black", markersize=4, zorder=4)
    ax.set_xticks(range(len(conds)), conds)
    ax.set_xlim(-0.5, len(conds) - 0.3)
    ax.set_title(m["label"], fontsize=9)
    t = m["test"]
    if t["p"] is not None:
        ax.set_xlabel(_p(t["p"]), fontsize=8)
    return figures._svg(fig)


def _summary_table(m: dict) -> str:
    head = "<tr><th>condition</th><th>n</th><th>mean</th><th>SD</th><th>median</th><th>min</th><th>max</th></tr>"
    body = "".join(f"<tr><td>{_e(c)}</td><td>{d['n']}</td><td>{_f(d['mean'])}</td><td>{_f(d['sd'])}</td>"
                   f"<td>{_f(d['median'])}</td><td>{_f(d['min'])}</td><td>{_f(d['max'])}</td></tr>"
                   for c, d in m["conditions"].items())
    return f"<table>{head}{body}</table>"


def _test_line(t: dict) -> str:
    if t["test"] is None:
        return f'<p class="note">{_e(t["note"])}.</p>'
    ci = f", 95% CI of the difference {_f(t['ci95'])}" if t.get("ci95") else ""
    diff = f", difference of the means {_f(t['difference'])}" if t.get("difference") is not None else ""
    sig = " <b>(p &lt; 0.05)</b>" if t["p"] is not None and t["p"] < 0.05 else ""
    note = f" {_e(t['note'])}." if t.get("note") else ""
    return (f"<p>{_e(t['test'])}: statistic {_f(t['statistic'])}, dof {_f(t['dof'], 1)}, {_p(t['p'])}{sig}; "
            f"{_e(t['effect'])} {_f(t['effect_size'])}{diff}{ci}.{note}</p>")


def render_study(results_dir: Union[str, Path], by: str = "condition", metrics: Optional[Sequence[str]] = None) -> tuple[str, dict]:
    """(the page, the figures as a JSON-ready dict) of a batch folder's trials.csv grouped by column `by`."""
    rows = load_results(results_dir)
    trials, left = trial_table(rows, by)
    comp = compare(trials, by, metrics)
    conds = list(dict.fromkeys(t[by] for t in trials))
    parts = [f"<h1>HPT4M study: {_trials(len(trials))} by {_e(by)}</h1>",
             '<div class="facts">' + "".join(f"<div>{_e(c)}<b>{_trials(sum(t[by] == c for t in trials))}</b></div>"
                                             for c in conds) + "</div>"]
    if left:
        parts.append('<div class="banner">Left out: ' + "; ".join(f"{_e(x['trial'])} ({_e(x['why'])})" for x in left)
                     + ".</div>")
    if not trials:
        parts.append('<div class="banner">No trial to compare.</div>')
    few = [c for c in conds if sum(t[by] == c for t in trials) < 2]
    if few:
        parts.append('<div class="banner">' + ", ".join(_e(c) for c in few) + ": one trial, so it is described "
                     "but not tested (a single value has no spread to test a difference against).</div>")
    if comp:
        sig = [m for m in comp if m["test"]["p"] is not None and m["test"]["p"] < 0.05]
        parts.append(f"<p>{len(comp)} metrics compared; {len(sig)} differ at p &lt; 0.05"
                     + (": " + ", ".join(_e(m["label"]) for m in sig) if sig else "")
                     + ". Tests: Welch's t-test (two conditions) or Welch's ANOVA (more), with pingouin; each metric "
                     "is one value per trial (a trial's instance figures are averaged over its instances). No "
                     "correction for the number of metrics tested.</p>")
        parts.append('<h2>Every trial, per metric</h2><p>Dots: one per trial; black: the condition\'s mean and '
                     "its 95% confidence interval.</p><div class=\"views\">"
                     + "".join(f"<figure style=\"flex:0 1 31%;min-width:250px\">{metric_svg(m)}</figure>" for m in comp)
                     + "</div>")
        for m in comp:
            parts += [f"<h2>{_e(m['label'])}</h2>", _summary_table(m), _test_line(m["test"])]
    sim = scanpath_similarity(results_dir, trials, by)
    if sim:
        from ..metrics.scanpath import MULTIMATCH_DIMENSIONS

        parts.append("<h2>Scanpath similarity</h2><p>MultiMatch between every two trials' scanpaths (1 = the same "
                     "path), averaged over the pairs within a condition and across two; a path of fewer than three "
                     "visits has none.</p><table><tr><th>conditions</th><th>pairs</th>"
                     + "".join(f"<th>{d}</th>" for d in MULTIMATCH_DIMENSIONS) + "</tr>"
                     + "".join(f"<tr><td>{_e(x['a'])} – {_e(x['b'])}</td><td>{x['pairs']}</td>"
                               + "".join(f"<td>{x[d]:.3f}</td>" for d in MULTIMATCH_DIMENSIONS) + "</tr>" for x in sim)
                     + "</table>")
    parts.append("<h2>Trials</h2><table><tr><th>trial</th><th>" + _e(by) + "</th></tr>"
                 + "".join(f"<tr><td>{_e(t['trial'])}</td><td>{_e(t[by])}</td></tr>" for t in trials) + "</table>")
    doc = {"by": by, "trials": trials, "left_out": left, "metrics": comp, "scanpath_similarity": sim}
    page = (f'<!doctype html><html lang="en"><head><meta charset="utf-8"><meta http-equiv="Content-Security-Policy" '
            f'content="{CSP}"><title>HPT4M study by {_e(by)}</title><style>{CSS}</style></head>'
            f"<body>{''.join(parts)}</body></html>")
    return page, doc


def write_study(results_dir: Union[str, Path], out: Optional[Union[str, Path]] = None, *, by: str = "condition",
                metrics: Optional[Sequence[str]] = None) -> tuple[Path, Path]:
    """Write the study page (default RESULTS_DIR/study.html) and its figures beside it (same name, .json)."""
    page, doc = render_study(results_dir, by, metrics)
    path = Path(out) if out is not None else Path(results_dir) / "study.html"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(page, encoding="utf-8")
    js = path.with_suffix(".json")
    js.write_text(json.dumps(doc, indent=2, default=float))
    return path, js
