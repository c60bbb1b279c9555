#!/usr/bin/env bash
# Set up (idempotent) and start the workbench on the built-in synthetic scene.
# Extra arguments go to `hpt4m serve`, e.g. scripts/demo.sh --port 8081
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
exec .venv/bin/hpt4m serve "$@"
