"""One module per CLI verb: HELP, add_arguments(parser), run(args) -> exit code."""

from __future__ import annotations

import importlib


def add_verb_parsers(sub, verbs: dict[str, str]) -> None:
    """Add one sub-parser per verb from its module hpt4m_app.commands.<module> (HELP, docstring, add_arguments, run)."""
    for verb, mod_name in verbs.items():
        mod = importlib.import_module(f"hpt4m_app.commands.{mod_name}")
        p = sub.add_parser(verb, help=mod.HELP.replace("%", "%%"), description=mod.__doc__)  # argparse %-formats help
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run)
