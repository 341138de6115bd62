#!/usr/bin/env bash
# Set up .venv-clip (if missing), then run only the tests marked `clip`.
# Extra arguments go to pytest.
#
# Why a second venv: open_clip needs torchvision, and PyPI's torchvision wheels
# do not import beside the CPU torch 2.13.0 wheel that .venv uses
# ("operator torchvision::nms does not exist"). torch 2.14.1 + torchvision
# 0.29.1 are a matching pair on these machines' disk; they are large
# (~5.5 GB with the CUDA libraries) but run on the CPU. Keeping them out of
# .venv keeps the default install small and CPU-only.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
VENV=.venv-clip
read -r -a TORCH_PAIR <<<"${EIF_CLIP_TORCH_SPEC:-torch==2.14.1 torchvision==0.29.1}"
start=$SECONDS
if [ ! -x "$VENV/bin/python" ]; then
  echo "creating $VENV with $($PY --version)"
  "$PY" -m venv "$VENV"
fi
# Python 3.11's venv does not write this (3.13's and virtualenv's do): it keeps
# git and ruff (which honours .gitignore) out of the venv.
[ -f "$VENV/.gitignore" ] || echo '*' >"$VENV/.gitignore"
log=$(mktemp)
pip_install() {
  if ! "$VENV/bin/python" -m pip install --disable-pip-version-check "$@" >"$log" 2>&1; then
    grep -v "is ignored" "$log" | tail -40
    echo "test-clip setup failed: pip could not install $* (full log: $log)" >&2
    exit 1
  fi
}
pip_install "${TORCH_PAIR[@]}"
pip_install open_clip_torch -e '.[dev,clip]'
rm -f "$log"
"$VENV/bin/python" -c "import open_clip, torch, torchvision; print('open_clip', open_clip.__version__, 'torch', torch.__version__, 'torchvision', torchvision.__version__, 'ready in $VENV')"
echo "$VENV setup took $((SECONDS - start)) s"
exec "$VENV/bin/python" -m pytest -m clip "$@"
