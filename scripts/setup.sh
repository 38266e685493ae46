#!/usr/bin/env bash
# Create (or reuse) .venv and install selftrig with the given extras, e.g. `setup.sh test`.
set -euo pipefail
cd "$(dirname "$0")/.."
extras="${1:-}"
PY="${PYTHON:-python3}"
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
. .venv/bin/activate
# pip's notes about this machine's extra (absent) package indexes are noise: filter them
quiet() { "$@" 2> >(grep -v "is neither a file nor a directory" >&2); }
quiet python -m pip install -q --upgrade pip >/dev/null
if [ -n "$extras" ]; then
  quiet python -m pip install -q -e ".[$extras]"
else
  quiet python -m pip install -q -e .
fi
