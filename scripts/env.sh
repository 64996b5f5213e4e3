# Source this file (bash): activates .venv and the colcon install space.
_ws_top="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck disable=SC1091
source "$_ws_top/.venv/bin/activate"
# colcon's setup scripts read unset variables.
set +u
# shellcheck disable=SC1091
source "$_ws_top/install/setup.bash"
export FASTRTPS_DEFAULT_PROFILES_FILE="${FASTRTPS_DEFAULT_PROFILES_FILE:-$_ws_top/src/actuator_bringup/config/fastdds_shm.xml}"
unset _ws_top
