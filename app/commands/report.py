"""Write the trial report of a `hpt4m process` run folder: one self-contained HTML file (no network)."""

from __future__ import annotations

HELP = "the HTML trial report of a run folder (timeline, head angles, per-instance metrics, views, events)"


def add_arguments(p) -> None:
    p.add_argument("run_dir", metavar="RUN_DIR", help="the --out folder of `hpt4m process`")
    p.add_argument("--out", help="the HTML file to write (default RUN_DIR/report.html)")
    p.add_argument("--attention", choices=("gaze", "current"), default="gaze",
                   help="what attends an instance: the still gaze line (default) or the OOI stage's current instance")
    p.add_argument("--fixation", type=float, metavar="DEG_S",
                   help="gaze hits need the head slower than this over 0.5 s (default 5 deg/s: I-VT sized for the head)")
    p.add_argument("--aoi-radius", type=float, metavar="M", help="a gaze line this close to an instance hits it (default ooi.current_radius)")
    p.add_argument("--json", metavar="OUT.json", help="also write the metrics (per instance, per trial, vs truth) as JSON")


def run(args) -> int:
    import json
    from pathlib import Path

    from hpt4m_app.commands.common import config_from_args
    from hpt4m.report import write_report

    config_from_args(args)  # a bad --config fails here, as with every verb (the report reads the run's own config)
    overrides = {"fixation_below_deg_s": args.fixation, "aoi_radius": args.aoi_radius}
    path = write_report(args.run_dir, args.out, attention=args.attention, **overrides)
    if args.json:
        from hpt4m.metrics import MetricParams, instance_metrics, load_trial, trial_metrics, truth_check

        trial = load_trial(args.run_dir)
        p = MetricParams.of(trial, args.attention, **overrides)
        out = {"trial": trial_metrics(trial, p), "instances": instance_metrics(trial, p),
               "truth": truth_check(trial, p) if trial.has_truth else None}
        Path(args.json).write_text(json.dumps(out, indent=2, default=float))
    print(f"report -> {path}")
    return 0
