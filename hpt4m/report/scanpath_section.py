"""The trial report's scanpath section: the ordered visits as a strip, the transition matrix as a heatmap, the
entropies and revisits, and on simulated trials the true visit order beside the tracked one."""

from __future__ import annotations

import html
from typing import Optional

import numpy as np

from ..metrics import MetricParams
from ..metrics.scanpath import trial_scanpaths
from ..metrics.trial import Trial
from . import figures


def _e(x) -> str:
    return html.escape("" if x is None else str(x))


def _f(x, nd: int = 2) -> str:
    return "–" if x is None else f"{x:.{nd}f}"


def strip_svg(paths: dict[str, dict], duration: float, same_as: Optional[dict[str, str]] = None) -> str:
    """One lane per path (label -> path_summary): each visit a bar from start to end, coloured by its AOI and
    labelled with its place in the order; same_as maps an AOI (a truth object) to the one whose colour it shares
    (the instance it matches), so that the tracked and the true lanes read alike."""
    plt = figures._plt()
    same_as = same_as or {}
    aois = list(dict.fromkeys(a for p in paths.values() for a in p["sequence"] if a not in same_as))
    cmap = plt.get_cmap("tab10")
    colour = {a: cmap(k % 10) for k, a in enumerate(aois)}
    colour.update({a: colour[b] for a, b in same_as.items() if b in colour})
    aois += [a for p in paths.values() for a in p["sequence"] if a in same_as and same_as[a] not in colour]
    colour.update({a: cmap((len(colour) + k) % 10) for k, a in enumerate(aois) if a not in colour})
    fig, ax = plt.subplots(figsize=(10, 0.55 * max(len(paths), 1) + 0.9))
    for lane, (label, p) in enumerate(reversed(list(paths.items()))):
        for k, v in enumerate(p["visits"]):
            ax.barh(lane, v["duration_s"], left=v["start_s"], height=0.6, color=colour[v["aoi"]], edgecolor="white")
            ax.text(v["start_s"] + v["duration_s"] / 2, lane, str(k + 1),
                    ha="center", va="center", fontsize=7, color="white")
    ax.set_yticks(range(len(paths)), list(reversed(list(paths))))
    ax.set_xlim(0, max(duration, 1e-3))
    ax.set_xlabel("time (s)")
    handles = [plt.Rectangle((0, 0), 1, 1, color=colour[a]) for a in aois]
    if handles:
        ax.legend(handles, aois, fontsize=7, **figures.OUTSIDE)
    return figures._svg(fig)


def matrix_svg(path: dict, title: str) -> str:
    """The transition probabilities as a heatmap, each cell labelled with its count."""
    plt = figures._plt()
    labels = path["aois"]
    counts = np.asarray(path["transition_counts"], dtype=float)
    probs = np.array([[np.nan if x is None else x for x in row] for row in path["transition_probabilities"]], float)
    n = len(labels)
    fig, ax = plt.subplots(figsize=(1.1 * n + 2.4, 0.8 * n + 1.4))
    im = ax.imshow(np.nan_to_num(probs, nan=0.0), cmap="Oranges", vmin=0.0, vmax=1.0)
    for i in range(n):
        for j in range(n):
            txt = "–" if not np.isfinite(probs[i, j]) else f"{probs[i, j]:.2f}\n({int(counts[i, j])})"
            dark = bool(np.isfinite(probs[i, j]) and probs[i, j] >= 0.6)  # white text on the dark cells
            ax.text(j, i, txt, ha="center", va="center", fontsize=7, color="white" if dark else "black")
    ax.set_xticks(range(n), labels, rotation=30, ha="right")
    ax.set_yticks(range(n), labels)
    ax.set_xlabel("to")
    ax.set_ylabel("from")
    ax.set_title(title, fontsize=9)
    fig.colorbar(im, ax=ax, fraction=0.046, pad=0.04, label="transition probability")
    return figures._svg(fig)


def _figures_table(paths: dict[str, dict]) -> str:
    cols = (("visits", "visits"), ("transitions", "transitions"), ("mean_visit_s", "mean visit s"),
            ("total_revisits", "revisits"), ("stationary_entropy_bits", "stationary entropy (bits)"),
            ("stationary_entropy_norm", "normalised"), ("transition_entropy_bits", "transition entropy (bits)"),
            ("transition_entropy_norm", "normalised"))
    head = "<tr><th>scanpath</th>" + "".join(f"<th>{_e(c)}</th>" for _, c in cols) + "</tr>"
    body = ""
    for label, p in paths.items():
        vals = [len(p["visits"]) if k == "visits" else p[k] for k, _ in cols]
        body += f"<tr><td>{_e(label)}</td>" + "".join(
            f"<td>{_f(v, 3) if isinstance(v, float) else _e('–' if v is None else v)}</td>" for v in vals) + "</tr>"
    return f"<table>{head}{body}</table>"


def section(trial: Trial, params: MetricParams, rows: list[dict], check: Optional[dict] = None) -> str:
    """The HTML of the section (a heading and its contents)."""
    sp = trial_scanpaths(trial, params, rows=rows, check=check or None)
    out = ["<h2>Scanpath and transitions</h2>"]
    paths = {f"person {k}": p for k, p in sp["people"].items()}
    if sp.get("truth") is not None:
        paths["truth"] = sp["truth"]
    if not any(p["visits"] for p in sp["people"].values()):
        out.append(f'<div class="banner">No scanpath: {_e(sp["note"])}. Its metrics (visits, transitions, '
                   "entropies, revisits) are empty, not zero.</div>")
        if sp.get("truth") is None or not sp["truth"]["visits"]:
            return "".join(out)
    duration = float(trial.t[-1] - trial.t0 + trial.period) if len(trial.t) else 0.0
    out.append("<p>The visits in the order they started (numbered), one lane per person"
               + (" and the simulator's true visits beneath, each truth object in the colour of the instance it "
                  "matches" if "truth" in paths else "") + ".</p>")
    same_as = {o["name"]: o["instance"]["name"] for o in (check or {}).get("objects", []) if o.get("instance")}
    out.append(strip_svg(paths, duration, same_as))
    order = sp.get("order")
    if order is not None:
        verdict = "reproduced exactly" if order["exact"] else f"differs from visit {order['first_difference'] + 1} on"
        out.append(f"<p>Visit order against the truth: <b>{verdict}</b>. Tracked (as the truth objects its "
                   f"instances match): {_e(' → '.join(order['sequence_as_truth']) or '–')}; true: "
                   f"{_e(' → '.join(order['truth_sequence']) or '–')}.</p>")
        mm = sp.get("multimatch_vs_truth")
        if mm:
            out.append("<p>MultiMatch similarity to the true scanpath (1 = identical): "
                       + ", ".join(f"{k} {v:.3f}" for k, v in mm.items()) + ".</p>")
    out.append(_figures_table(paths))
    out.append('<div class="views">' + "".join(
        f"<figure>{matrix_svg(p, f'transitions, {label}')}</figure>" for label, p in paths.items() if len(p["aois"]) > 0)
        + "</div>")
    out.append("<p>Entropies after Krejtz et al. (2015): stationary H<sub>s</sub> = −Σ π<sub>i</sub> log₂ π<sub>i</sub> "
               "(π: the share of visits on each instance), transition H<sub>t</sub> = −Σ π<sub>i</sub> Σ "
               "p<sub>ij</sub> log₂ p<sub>ij</sub>; normalised by log₂ of the instances visited.</p>")
    return "".join(out)
