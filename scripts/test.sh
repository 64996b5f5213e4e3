#!/usr/bin/env bash
# Sets up the workspace if needed, then runs every test (pure, node, process level).
set -euo pipefail
top="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$top"
bash scripts/setup.sh
# shellcheck disable=SC1091
source scripts/env.sh
exec python -m pytest "$@"
