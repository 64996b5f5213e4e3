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

"""Command-line helpers of the bag tools (no rclpy).

Flag values are checked while parsing, as ros2bag's `check_positive_float`
and friends do, so a bad value is one argparse error line (exit code 2)
before anything starts.
"""

from __future__ import annotations

import argparse
import re
import sys


def _number(kind, value):
    try:
        return kind(value)
    except (TypeError, ValueError):
        raise argparse.ArgumentTypeError(
            f"'{value}' is not a valid {'integer' if kind is int else 'number'}") from None


def positive_float(value) -> float:
    number = _number(float, value)
    if not number > 0.0 or number == float('inf'):
        raise argparse.ArgumentTypeError(f'{value} is not in the valid range (> 0.0)')
    return number


def non_negative_float(value) -> float:
    number = _number(float, value)
    if not number >= 0.0 or number == float('inf'):
        raise argparse.ArgumentTypeError(f'{value} is not in the valid range (>= 0.0)')
    return number


def positive_int(value) -> int:
    number = _number(int, value)
    if number < 1:
        raise argparse.ArgumentTypeError(f'{value} is not in the valid range (>= 1)')
    return number


def non_negative_int(value) -> int:
    number = _number(int, value)
    if number < 0:
        raise argparse.ArgumentTypeError(f'{value} is not in the valid range (>= 0)')
    return number


def regex(value) -> str:
    try:
        re.compile(value)
    except re.error as exc:
        raise argparse.ArgumentTypeError(f"'{value}' is not a valid regular expression: "
                                         f'{exc}') from None
    return value


def key_value(value) -> tuple:
    key, sep, val = value.partition('=')
    if not sep or not key:
        raise argparse.ArgumentTypeError(f"'{value}' is not of the form KEY=VALUE")
    return key, val


def cli_args(args=None, program: str = 'ros2 bag') -> list:
    """Return the command's own arguments: `args`, else sys.argv[1:], without --ros-args ...

    A bad `--ros-args` part (a params file that is missing or not YAML, an
    unknown ROS argument, a malformed `-p`) ends the program here with one
    line on stderr and exit code 2, as every node of the workspace does.
    """
    argv = list(sys.argv[1:] if args is None else args)
    try:
        from rclpy.utilities import remove_ros_args
    except ImportError:                      # no ROS: nothing to strip
        return argv
    from actuator_ros_utils.ros_args import check_ros_arguments, rcl_error_text
    reason = check_ros_arguments(['prog'] + argv)
    if not reason:
        try:
            return remove_ros_args(['prog'] + argv)[1:]
        except Exception as exc:  # noqa: BLE001 - rcl's own refusal, made one line
            reason = rcl_error_text(exc)
    print(f'{program}: {reason}', file=sys.stderr, flush=True)
    raise SystemExit(2)


def init_rclpy(program: str, args, **kwargs) -> None:
    """rclpy.init(args=args, ...); what rcl refuses there is one line and exit code 2."""
    import rclpy
    try:
        rclpy.init(args=args, **kwargs)
    except Exception as exc:  # noqa: BLE001 - RCLError, UnknownROSArgsError, ...
        from actuator_ros_utils.ros_args import rcl_error_text
        print(f'{program}: {rcl_error_text(exc)}', file=sys.stderr, flush=True)
        raise SystemExit(2) from None


def error(program: str, message) -> int:
    """Print one error line on stderr; return the exit code.

    2 for a refused bag (RefusedBag: a path out of the bag, a symbolic link, a bomb),
    else 1.
    """
    print(f'{program}: {message}', file=sys.stderr, flush=True)
    return getattr(message, 'exit_code', 1)
