# Copyright 2026 The actuator project authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""Find a package's executable the way `ros2 run` does, for machines without ros2cli.

`ros2 run PKG EXE` asks the ament index for the package prefix and runs
`<prefix>/lib/<PKG>/<EXE>` if it is a file with its run bit. This module does
the same with ament_index_python, so the experiment runner, the tests and
`scripts/ros2_run` start exactly what `ros2 run` would start on a Jazzy install.
"""

import os
import sys

from ament_index_python.packages import PackageNotFoundError, get_package_prefix


class ExecutableNotFoundError(LookupError):
    """The package or its executable is not where `ros2 run` looks."""


def resolve_executable(package: str, executable: str) -> str:
    """Absolute path of `lib/<package>/<executable>` under the package prefix."""
    try:
        prefix = get_package_prefix(package)
    except PackageNotFoundError as exc:
        raise ExecutableNotFoundError(
            f"package '{package}' is not in the ament index "
            f"(AMENT_PREFIX_PATH={os.environ.get('AMENT_PREFIX_PATH', '')!r}); "
            'was install/setup.bash sourced?') from exc
    path = os.path.join(prefix, 'lib', package, executable)
    if not os.path.isfile(path) or not os.access(path, os.X_OK):
        found = list_executables(package)
        raise ExecutableNotFoundError(
            f"no executable '{executable}' in package '{package}' ({path}); "
            f'it has: {", ".join(found) or "none"}')
    return path


def list_executables(package: str) -> list:
    """Names of the runnable files in `lib/<package>/`, sorted."""
    lib_dir = os.path.join(get_package_prefix(package), 'lib', package)
    if not os.path.isdir(lib_dir):
        return []
    return sorted(
        name for name in os.listdir(lib_dir)
        if os.path.isfile(os.path.join(lib_dir, name))
        and os.access(os.path.join(lib_dir, name), os.X_OK))


def main(argv=None) -> int:
    """`python -m actuator_ros_utils.executables PKG EXE [ARGS...]`: exec like `ros2 run`."""
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) < 2:
        print('usage: ros2_run PKG EXE [ARGS...]', file=sys.stderr)
        return 2
    try:
        path = resolve_executable(argv[0], argv[1])
    except ExecutableNotFoundError as exc:
        print(f'ros2_run: {exc}', file=sys.stderr)
        return 1
    os.execv(path, [path] + argv[2:])
    return 0  # not reached


if __name__ == '__main__':
    sys.exit(main())
