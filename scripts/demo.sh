#!/usr/bin/env bash
# Set up, then run the main job: a walk through a generated house, pictures in out/demo.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
exec .venv/bin/eif demo "$@"
