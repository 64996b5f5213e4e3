#!/usr/bin/env bash
# Runs every benchmark and rewrites docs/BENCHMARKS.md (medians, same-run ratios, machine, date).
set -euo pipefail
top="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$top"
bash scripts/setup.sh
# shellcheck disable=SC1091
source scripts/env.sh
exec python benchmarks/run_all.py "$@"
