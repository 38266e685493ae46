#!/usr/bin/env bash
# Quick start, main job: set up and reproduce the paper's three examples + the HTML report.
# Usage: bash scripts/main.sh [extra args for `selftrig reproduce all`, e.g. --runs 100]
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
. .venv/bin/activate
selftrig reproduce all --out out "$@"
echo "report: $(pwd)/out/report.html"
