#!/usr/bin/env bash
# Set up (idempotent, with the test and training extras and Debian's chromium) and run the test suite.
# Extra arguments go to pytest, e.g. scripts/test.sh -k config. The default run leaves out the tests marked
# slow (pyproject.toml's addopts); scripts/test.sh -m slow runs just those, scripts/test.sh -m "" everything.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh --dev
exec .venv/bin/python -m pytest "$@"
