"""The index page of a batch: one line per trial, linking its report (relative links, no network)."""

from __future__ import annotations

import html
from pathlib import Path
from typing import Union

from .html import CSP, CSS


def write_index(path: Union[str, Path], trials: list[dict]) -> Path:
    """trials: dicts with name, status ("ok" / "failed" / "skipped"), error, and the figures of its first row."""
    e = html.escape
    rows = []
    for t in trials:
        ok = t["status"] != "failed"
        link = f'<a href="{e(t["name"])}/report.html">{e(t["name"])}</a>' if ok else e(t["name"])
        figs = (f"{t.get('frames', '')}", f"{t.get('ooi_type') or '–'}",
                "–" if t.get("instances") in (None, "") else f"{t.get('discovered')}/{t.get('instances')}",
                f"{t.get('alerts', '')}")
        cells = "".join(f"<td>{e(str(x))}</td>" for x in figs)
        status = e(t["status"]) + (f": {e(t.get('error', ''))}" if not ok else "")
        rows.append(f'<tr{"" if ok else " class=alert"}><td>{link}</td><td class=l>{e(t.get("source", ""))}</td>'
                    f"<td class=l>{status}</td>{cells}</tr>")
    n_bad = sum(t["status"] == "failed" for t in trials)
    page = (f'<!doctype html><html lang="en"><head><meta charset="utf-8"><meta http-equiv="Content-Security-Policy" '
            f'content="{CSP}"><title>HPT4M batch: {len(trials)} trials</title><style>{CSS}</style></head><body>'
            f"<h1>HPT4M batch: {len(trials)} trials, {n_bad} failed</h1><p>Merged table: "
            f'<a href="trials.csv">trials.csv</a> (one row per trial and instance).</p><table><tr><th>trial</th>'
            "<th>source</th><th>status</th><th>frames</th><th>OOI type</th><th>discovered</th><th>alerts</th></tr>"
            + "".join(rows) + "</table></body></html>")
    out = Path(path)
    out.write_text(page, encoding="utf-8")
    return out
