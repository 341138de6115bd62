#!/usr/bin/env bash
# Set up, then run the checks CI runs: ruff, the layer rule and the fast test set.
# Extra arguments go to pytest (e.g. `-m slow` for the slow set).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
.venv/bin/ruff check .
exec .venv/bin/python -m pytest "$@"
