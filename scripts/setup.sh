#!/usr/bin/env bash
# Sets up the workspace from nothing: .venv with the pinned wheels, then colcon build.
# Re-running when nothing changed skips both steps (stamps in .venv/ and install/).
set -euo pipefail
top="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$top"
# Several shells may run this at once (tests, benchmarks): one at a time.
exec 9>"$top/.setup.lock"
flock 9
python="${PYTHON:-python3}"

if [ ! -x .venv/bin/python ]; then
  echo "setup: creating .venv"
  "$python" -m venv .venv
fi
req_hash="$(sha256sum requirements.txt | cut -d' ' -f1)"
if [ "$(cat .venv/.requirements.sha256 2>/dev/null || true)" != "$req_hash" ]; then
  echo "setup: installing pinned requirements"
  .venv/bin/python -m pip install --quiet --disable-pip-version-check -r requirements.txt 2>&1 \
    | grep -v "is ignored: it is neither a file nor a directory" || true
  .venv/bin/python -c "import rclpy, std_msgs.msg, sensor_msgs.msg, numpy, cv2, rosbags, scipy" \
    || { echo "setup: the environment does not import; see the pip output above" >&2; exit 1; }
  echo "$req_hash" > .venv/.requirements.sha256
fi

# Build only when a package source, colcon.meta or the requirements changed.
src_hash="$( { find src -type f \( -path '*/__pycache__' -prune -o -print \) | LC_ALL=C sort | xargs sha256sum; \
  sha256sum colcon.meta requirements.txt; } | sha256sum | cut -d' ' -f1)"
if [ "$(cat install/.source.sha256 2>/dev/null || true)" != "$src_hash" ] || [ ! -f install/setup.bash ]; then
  echo "setup: colcon build"
  # shellcheck disable=SC1091
  source .venv/bin/activate
  # A source file deleted since the last build leaves a dangling link that
  # colcon's symlink install trips over.
  [ -d build ] && find build install -xtype l -delete 2>/dev/null || true
  colcon build --symlink-install 2>&1 | tail -n 5
  [ -f install/setup.bash ] || { echo "setup: colcon build wrote no install/setup.bash" >&2; exit 1; }
  echo "$src_hash" > install/.source.sha256
fi
echo "setup: ready (source scripts/env.sh to use the workspace in a shell)"
