#!/usr/bin/env bash
# Robustness map of the declared uncertainty set (headless staircase, heat maps side by side):
#   scripts/robustness_map.sh --modes operator linearised_pi pi --y late_samples --out map.png
set -euo pipefail
top="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$top"
# shellcheck disable=SC1091
source scripts/env.sh
exec python -m actuator_bringup.robustness_map "$@"
