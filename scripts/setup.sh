#!/usr/bin/env bash
# Create .venv (if missing) and install eif-agent into it with the dev tools.
# Idempotent: a second run only checks that everything is installed.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  echo "creating .venv with $($PY --version)"
  "$PY" -m venv .venv
fi
log=$(mktemp)
if ! .venv/bin/python -m pip install --disable-pip-version-check -e '.[dev]' >"$log" 2>&1; then
  grep -v "is ignored" "$log" | tail -40
  echo "setup failed: pip could not install eif-agent (full log: $log)" >&2
  exit 1
fi
rm -f "$log"
.venv/bin/python -c "import eif_agent, numba; print('eif-agent', eif_agent.__version__, 'ready in .venv')"
