#!/usr/bin/env bash
# Sets up the workspace if needed, then runs the main job: the simulated closed-loop experiment.
set -euo pipefail
top="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$top"
bash scripts/setup.sh
# shellcheck disable=SC1091
source scripts/env.sh
exec "$top/scripts/ros2_run" actuator_bringup experiment "$@"
