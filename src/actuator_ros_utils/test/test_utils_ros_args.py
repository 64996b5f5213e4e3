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

"""One readable line for every start-up mistake in --ros-args (pure part)."""

import pytest

from actuator_ros_utils.ros_args import (check_params_file, check_ros_arguments, params_files,
                                         rcl_error_text, ros_arguments)


def test_ros_arguments_and_params_files_are_found():
    argv = ['exe', '--foo', '--ros-args', '-p', 'a:=1', '--params-file', 'x.yaml', '--', 'b',
            '--ros-args', '--params-file']
    assert ros_arguments(argv) == ['-p', 'a:=1', '--params-file', 'x.yaml', '--params-file']
    assert params_files(argv) == ['x.yaml', None]


@pytest.mark.parametrize('text, words', [
    ('a: [1\n', 'is not valid YAML at line 2'),
    ('- 1\n- 2\n', 'must be a mapping of node names'),
    ('plant:\n  ros__parameters: 3\n', "entry 'plant' must hold a 'ros__parameters' mapping"),
    ('plant: 3\n', "entry 'plant' must hold"),
    ('\xff\xfe', 'not UTF-8'),
])
def test_bad_params_files_are_one_line_each(tmp_path, text, words):
    path = tmp_path / 'p.yaml'
    path.write_bytes(text.encode('latin-1'))
    reason = check_params_file(str(path))
    assert words in reason and '\n' not in reason and str(path) in reason


def test_missing_directory_and_good_files(tmp_path):
    assert 'does not exist' in check_params_file(str(tmp_path / 'nope.yaml'))
    assert 'is a directory' in check_params_file(str(tmp_path))
    assert check_params_file(None) == '--params-file needs a file name'
    good = tmp_path / 'good.yaml'
    good.write_text('/**:\n  ros__parameters:\n    a: 1\n')
    empty = tmp_path / 'empty.yaml'
    empty.write_text('')
    assert check_params_file(str(good)) == '' and check_params_file(str(empty)) == ''
    assert check_ros_arguments(['x', '--ros-args', '--params-file', str(good)]) == ''
    assert 'does not exist' in check_ros_arguments(
        ['x', '--ros-args', '--params-file', str(good), '--params-file', 'nope.yaml'])


class RCLError(RuntimeError):
    pass


class UnknownROSArgsError(RuntimeError):
    pass


@pytest.mark.parametrize('exc, expected', [
    (RCLError("failed to initialize rcl: Couldn't parse parameter override rule: '-p mode:='. "
              'Error: error not set, at /project/src/rcl/arguments.c:352'),
     "couldn't parse parameter override rule: '-p mode:=' (no value, or not a valid one)"),
    (RCLError("failed to initialize rcl: Couldn't parse trailing -r flag. No remap rule found., "
              'at /project/src/rcl/arguments.c:384'),
     "couldn't parse trailing -r flag. No remap rule found"),
    (UnknownROSArgsError("['--nonsense', '--more']"),
     'unknown ROS argument(s): --nonsense --more'),
])
def test_rcl_errors_become_one_readable_line(exc, expected):
    assert rcl_error_text(exc) == expected
