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

"""stderr_held: what C code writes to fd 2 is held, then dropped or written out."""

import os

import pytest

from actuator_ros_utils.stderr_hold import stderr_held


def test_held_text_is_written_out_at_the_end(capfd):
    with stderr_held():
        os.write(2, b'rcl says something\n')
        assert capfd.readouterr().err == ''   # held, not yet written
    assert capfd.readouterr().err == 'rcl says something\n'


def test_held_text_is_dropped_on_request(capfd):
    with stderr_held() as drop:
        os.write(2, b'rcl error log\n')
        drop.append(True)
    assert capfd.readouterr().err == ''


def test_held_text_is_written_out_when_the_block_raises(capfd):
    with pytest.raises(RuntimeError, match='boom'):
        with stderr_held():
            os.write(2, b'before the error\n')
            raise RuntimeError('boom')
    assert capfd.readouterr().err == 'before the error\n'


def test_fd_2_is_restored(capfd):
    with stderr_held() as drop:
        drop.append(True)
    os.write(2, b'after\n')
    assert capfd.readouterr().err == 'after\n'
