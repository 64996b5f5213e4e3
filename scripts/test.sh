#!/usr/bin/env bash
# Sets up the workspace if needed, then runs every test (pure, node, process level).
#   bash scripts/test.sh [pytest args]         every test
#   bash scripts/test.sh --fast [pytest args]  the fast lane: no process, no DDS (-m "not process")
# Both run on pytest-xdist workers, each with its own ROS domain (conftest.py reserves
# one per process); a test module stays on one worker, so the module-scoped runs it
# shares are made once. Every test: one worker more than the machine has cores (the
# process tests spend a third of their time waiting on DDS, timers and dwell times, which
# the extra worker fills); the fast lane is CPU-bound: one worker per core.
# TEST_WORKERS=N sets the number of workers (0: one process, no xdist); `-n`/`-p no:xdist`
# among the arguments take precedence.
set -euo pipefail
top="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$top"
lane=()
cores="$(nproc)"
default_workers=$((cores + 1))
if [ "${1:-}" = "--fast" ]; then
  shift
  lane=(-m "not process")
  default_workers="$cores"
fi
bash scripts/setup.sh
# shellcheck disable=SC1091
source scripts/env.sh
# Bytecode goes to .pycache/ (never beside the sources), whatever PYTHONDONTWRITEBYTECODE
# says: without it each worker rewrites every test module's asserts again (the fast lane's
# collection: 16.6 s -> 7.0 s per worker) and every node process a test starts compiles
# the project's modules again (the controller's imports: 1.01 -> 0.76 s).
export PYTHONPYCACHEPREFIX="${PYTHONPYCACHEPREFIX:-$top/.pycache}"
unset PYTHONDONTWRITEBYTECODE
workers=("-n" "${TEST_WORKERS:-$default_workers}" "--dist" "loadscope")
for arg in "$@"; do
  case "$arg" in
    -n|-n*|--numprocesses|--numprocesses=*|no:xdist|--pdb|--trace) workers=() ;;
  esac
done
if [ "${TEST_WORKERS:-$default_workers}" = "0" ]; then
  workers=()
fi
exec python -m pytest "${workers[@]}" "${lane[@]}" "$@"
