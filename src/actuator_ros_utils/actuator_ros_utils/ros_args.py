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

"""Start-up checks of a node's command line, before rcl sees it (no rclpy).

rcl refuses a bad `--ros-args` part with a message meant for its developers
("... at /project/src/parse.c:782, at /project/src/rcl/arguments.c:415")
and logs a second line of its own. `check_ros_arguments` finds what a user
gets wrong most (a params file that is missing, unreadable, not YAML, or not
the `node: {ros__parameters: {...}}` layout) and says it in one line;
`rcl_error_text` makes whatever rcl still refuses one readable line.
"""

import re

import yaml


def ros_arguments(argv) -> list:
    """Return the arguments between each `--ros-args` and the next `--` (or the end)."""
    found, inside = [], False
    for arg in argv:
        if arg == '--ros-args':
            inside = True
        elif arg == '--' and inside:
            inside = False
        elif inside:
            found.append(arg)
    return found


def params_files(argv) -> list:
    """Paths given with `--params-file` in the ROS arguments (None where the path is missing)."""
    args = ros_arguments(argv)
    return [args[i + 1] if i + 1 < len(args) else None
            for i, arg in enumerate(args) if arg == '--params-file']


def check_params_file(path) -> str:
    """'' if `path` is a readable ROS 2 parameter file, else the reason in one line."""
    if path is None:
        return '--params-file needs a file name'
    try:
        with open(path, encoding='utf-8') as stream:
            data = yaml.safe_load(stream)
    except FileNotFoundError:
        return f"params file '{path}' does not exist"
    except IsADirectoryError:
        return f"params file '{path}' is a directory"
    except OSError as exc:
        return f"params file '{path}' cannot be read: {exc.strerror or exc}"
    except UnicodeDecodeError:
        return f"params file '{path}' is not UTF-8 text"
    except yaml.YAMLError as exc:
        mark = getattr(exc, 'problem_mark', None)
        where = f' at line {mark.line + 1}, column {mark.column + 1}' if mark else ''
        problem = getattr(exc, 'problem', None) or str(exc).splitlines()[0]
        return f"params file '{path}' is not valid YAML{where}: {problem}"
    if data is None:
        return ''
    if not isinstance(data, dict):
        return (f"params file '{path}' must be a mapping of node names to "
                f"{{ros__parameters: ...}}, got a {type(data).__name__}")
    for node, section in data.items():
        if not isinstance(section, dict) or not isinstance(section.get('ros__parameters'), dict):
            return (f"params file '{path}': entry {node!r} must hold a 'ros__parameters' "
                    'mapping')
    return ''


def check_ros_arguments(argv) -> str:
    """'' if nothing is wrong that we can see before rcl, else one line saying what is."""
    for path in params_files(argv):
        reason = check_params_file(path)
        if reason:
            return reason
    return ''


_RCL_PREFIX = re.compile(r'^failed to initialize rcl:\s*', re.IGNORECASE)
_RCL_WHERE = re.compile(r',? at /\S+:\d+')


def rcl_error_text(exc: BaseException) -> str:
    """One readable line for an exception rclpy.init raised (RCLError, UnknownROSArgsError)."""
    name = type(exc).__name__
    text = str(exc)
    if name == 'UnknownROSArgsError':
        unknown = re.findall(r"'([^']*)'", text) or [text]
        return f'unknown ROS argument(s): {" ".join(unknown)}'
    text = _RCL_WHERE.sub('', _RCL_PREFIX.sub('', text)).strip()
    text = text.replace('. Error: error not set', ' (no value, or not a valid one)')
    text = text.rstrip('.').strip()
    line = ' '.join(text.split())
    return line[:1].lower() + line[1:] if line else name
