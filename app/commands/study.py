"""Compare the conditions of a study: the trials of a `hpt4m batch --manifest` folder grouped by a manifest column.

Writes RESULTS_DIR/study.html (per metric: each condition's n, mean, SD, median and range, Welch's t-test or ANOVA
with its effect size and the 95% CI of the difference, a plot of every trial's value) and study.json (the same
figures). A condition with one trial is described, not tested, and the page says why.
"""

from __future__ import annotations

HELP = "compare a batch's conditions: per-condition summaries, tests (pingouin), every trial plotted (study.html)"


def add_arguments(p) -> None:
    p.add_argument("results_dir", metavar="RESULTS_DIR", help="the --out folder of `hpt4m batch` (its trials.csv)")
    p.add_argument("--by", default="condition", help="the manifest column whose values are the conditions (default condition)")
    p.add_argument("--metric", action="append", metavar="NAME",
                   help="compare only this metric (a trials.csv column, e.g. mean_visit_s); repeatable (default: all)")
    p.add_argument("--out", help="the HTML file to write (default RESULTS_DIR/study.html; the JSON beside it)")


def run(args) -> int:
    from hpt4m_app.commands.common import config_from_args
    from hpt4m.report.study import write_study

    config_from_args(args)
    page, js = write_study(args.results_dir, args.out, by=args.by, metrics=args.metric)
    print(f"study -> {page} ({js.name})")
    return 0
