"""`hpt4m` command line: one module per verb under app/commands, one error boundary here."""

from __future__ import annotations

import argparse
import sys

from hpt4m_app.commands import add_verb_parsers
from hpt4m_app.threads import limit_blas_threads

# verb -> module under hpt4m_app.commands
VERBS = {
    "info": "info",
    "record": "record",
    "serve": "serve",
    "process": "process",
    "report": "report",
    "batch": "batch",
    "study": "study",
    "eval": "evaluate",
    "bench": "bench",
    "bench-serve": "bench_serve",
    "train-ooi": "train_ooi",
    "config": "config",
    "classify": "classify",
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="hpt4m", description="Head pose trajectory tracking with temporal thermal maps.")
    parser.add_argument("--config", help="YAML file overriding configs/default.yaml (only the keys it names)")
    sub = parser.add_subparsers(dest="verb", metavar="VERB")
    sub.required = True
    add_verb_parsers(sub, VERBS)
    return parser


def main(argv: list[str] | None = None) -> int:
    limit_blas_threads()  # here, not on import: before the verbs' modules load numpy (from the console script)
    from hpt4m.errors import HPT4MError

    args = build_parser().parse_args(argv)
    try:
        if args.config:  # every verb fails on a bad file, whether or not it reads the settings it names
            from hpt4m_app.settings import load_app_config

            load_app_config(args.config)
        return int(args._run(args) or 0)
    except HPT4MError as e:
        red = "\033[31m" if sys.stderr.isatty() else ""
        reset = "\033[0m" if red else ""
        print(f"{red}hpt4m {args.verb}: error: {e}{reset}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"hpt4m {args.verb}: interrupted", file=sys.stderr)
        return 130
    except OSError as e:  # a full disk or quota while writing: one line naming the path, not a traceback
        import errno

        if e.errno not in (errno.ENOSPC, errno.EDQUOT, errno.EFBIG):
            raise
        where = e.filename or getattr(args, "out", None) or "the output folder"
        print(f"hpt4m {args.verb}: error: {where}: {e.strerror}; what was written before it is kept "
              "(free space and run again)", file=sys.stderr)
        return 2


def entrypoint() -> None:
    sys.exit(main())


if __name__ == "__main__":
    entrypoint()
