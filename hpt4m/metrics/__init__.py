"""Attention metrics of a trial, per OOI instance (as an area of interest) and per trial, from a run folder.

`load_trial(run_dir)` reads what `hpt4m process` wrote; `instance_metrics(trial)` and `trial_metrics(trial)`
compute the figures; `truth_check(trial)` compares them with a simulated trial's ground truth.
"""

from .attention import MetricParams, instance_metrics, trial_metrics, visits
from .table import trial_rows, write_trials_csv
from .trial import REQUIRED_FILES, Trial, load_trial
from .truth import truth_check

__all__ = ["MetricParams", "instance_metrics", "trial_metrics", "visits", "REQUIRED_FILES", "Trial", "load_trial",
           "truth_check", "trial_rows", "write_trials_csv"]
