#!/usr/bin/env bash
# Sets up the workspace if needed, then runs every test (pure, node, process level).
#   bash scripts/test.sh [pytest args]         every test
#   bash scripts/test.sh --fast [pytest args]  the fast lane: no process, no DDS (-m "not process")
set -euo pipefail
top="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$top"
lane=()
if [ "${1:-}" = "--fast" ]; then
  shift
  lane=(-m "not process")
fi
bash scripts/setup.sh
# shellcheck disable=SC1091
source scripts/env.sh
exec python -m pytest "${lane[@]}" "$@"
