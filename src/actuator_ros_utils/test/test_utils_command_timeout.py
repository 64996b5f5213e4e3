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

"""The command-timeout state machine behind 'falls to 0 Pa when commands stop'."""

import math

import pytest

from actuator_ros_utils.command_timeout import CommandTimeout


def test_nothing_times_out_before_the_first_command():
    timeout = CommandTimeout(0.5)
    assert timeout.check(100.0) is None and not timeout.timed_out and not timeout.active
    assert timeout.age_s(100.0) is None


def test_timeout_is_reported_once_and_the_next_command_resumes():
    timeout = CommandTimeout(0.5)
    assert timeout.command(10.0) is None and timeout.active
    assert timeout.check(10.49) is None
    assert timeout.check(10.5) == 'timeout' and timeout.timed_out and not timeout.active
    assert [timeout.check(t) for t in (10.6, 11.0, 50.0)] == [None, None, None]
    assert timeout.command(50.1) == 'resumed' and timeout.active
    assert timeout.command(50.2) is None
    assert timeout.check(50.69) is None and timeout.check(50.7) == 'timeout'
    assert timeout.age_s(51.0) == pytest.approx(0.8)


def test_a_shorter_timeout_applies_from_the_next_check_and_reset_waits_again():
    timeout = CommandTimeout(5.0)
    timeout.command(0.0)
    timeout.timeout_s = 0.1
    assert timeout.check(0.2) == 'timeout'
    timeout.reset()
    assert timeout.check(100.0) is None and timeout.command(100.0) is None


@pytest.mark.parametrize('bad', [0.0, -1.0, math.nan, math.inf])
def test_timeout_must_be_positive_and_finite(bad):
    with pytest.raises(ValueError, match='command timeout'):
        CommandTimeout(bad)
