"""Evaluate a stage against ground truth: `hpt4m eval WHAT SOURCE --json OUT`.

Each WHAT is one module app/commands/eval_WHAT.py with HELP, add_arguments(p) and run(args).
"""

from __future__ import annotations

import importlib

HELP = "evaluate tracking / thermal / search / clustered against ground truth"

KINDS = ("tracking", "thermal", "search", "clustered")


def add_arguments(p) -> None:
    sub = p.add_subparsers(dest="what", metavar="WHAT")
    sub.required = True
    for what in KINDS:
        try:
            mod = importlib.import_module(f"app.commands.eval_{what}")
        except ModuleNotFoundError as e:
            if e.name == f"app.commands.eval_{what}":
                continue
            raise
        sp = sub.add_parser(what, help=mod.HELP, description=mod.__doc__)
        mod.add_arguments(sp)
        sp.set_defaults(_run=mod.run)


def run(args) -> int:  # replaced by the chosen sub-verb's run via set_defaults
    raise AssertionError("unreachable: argparse sets _run of the eval sub-verb")
