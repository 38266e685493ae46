#!/usr/bin/env bash
# Quick start, tests: set up, lint (ruff), type-check (mypy on src/), run the default test suite.
# Long checks are marked `slow`: run them with `bash scripts/test.sh -m slow`.
set -uo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh test || exit 1
. .venv/bin/activate
# the HTML report is rendered in a real headless browser by a test; install Debian's chromium
if ! command -v chromium >/dev/null 2>&1 && [ "$(id -u)" = "0" ] && command -v apt-get >/dev/null; then
  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium) >/dev/null 2>&1 \
    || echo "warning: could not install chromium; browser tests will be skipped (visible in the summary)"
fi
echo "== ruff"; ruff check src tests benchmarks examples || exit 1
echo "== mypy"; mypy || exit 1
echo "== pytest"
marker=("-m" "not slow")
for a in "$@"; do [ "$a" = "-m" ] && marker=(); done
python -m pytest -n 2 "${marker[@]}" "$@"
rc=$?
if [ $rc -eq 5 ]; then echo "error: pytest collected no tests"; exit 1; fi
exit $rc
