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

"""The freezes a controller's log reports, on the run's time axis."""

import math

import pytest

from actuator_bringup.controller_log import frozen_spans_s, restarted_after_s

T0_NS = 1797822101_796587228
# Lines as a loaded run's controller.log had them (the first freeze: the plant had not yet
# taken the first command).
LOG = """\
[INFO] [1797822096.340913863] [controller]: controller: mode operator, commands in [0, 15902.6] Pa
[WARN] [1797822100.000814625] [controller]: pressure commands not applied (plant/pressure \
reports 0 Pa where the commands give 3100-3100 Pa): control frozen (no integration, no \
estimation), command set to the safe pressure 0 Pa until an applier follows again
[INFO] [1797822100.601744635] [controller]: pressure commands applied again: control resumed \
from the applied pressure
Traceback (most recent call last):
[WARN] [1797822103.5] [controller]: pressure commands not applied (plant/pressure stale)
[WARN] [1797822103.6] [controller]: pressure commands not applied (plant/pressure stale)
[INFO] [1797822104.0] [controller]: pressure commands applied again: control resumed
[WARN] [1797822110.25] [controller]: pressure commands not applied (nothing subscribes)
"""


def test_each_freeze_is_placed_on_the_record_time_axis_until_its_resume():
    spans = frozen_spans_s(LOG, T0_NS)
    assert len(spans) == 3
    assert spans[0] == pytest.approx((-1.795772603, -1.194842593))
    assert spans[1] == pytest.approx((1.703412772, 2.203412772))   # a repeated WARN: one
    assert spans[2][0] == pytest.approx(8.453412772) and math.isinf(spans[2][1])


def test_a_log_without_freezes_or_in_another_format_gives_none():
    assert frozen_spans_s('', T0_NS) == []
    assert frozen_spans_s('pressure commands not applied: plain text\n', T0_NS) == []
    assert frozen_spans_s('[INFO] [1.0] [controller]: pressure commands applied again\n',
                          0) == []


def test_a_step_starts_over_at_the_last_restart_a_freeze_overlapping_it_causes():
    spans = [(1.0, 1.5), (3.0, 3.2), (10.0, 10.1)]
    # Step from 0.5 s, looked at until 4 s, restart 0.8 s after each resume: over at 4.0 s.
    assert restarted_after_s(spans, 0.5, 4.0, 0.8) == pytest.approx(3.5)
    # A freeze whose restart ended before the step does not count; one after its end neither.
    assert restarted_after_s(spans, 2.4, 2.9, 0.8) == 0.0
    assert restarted_after_s(spans, 2.2, 2.9, 0.8) == pytest.approx(0.1)   # 1.5 + 0.8 = 2.3
    assert restarted_after_s([(5.0, math.inf)], 4.0, 6.0) == math.inf
    assert restarted_after_s([], 0.0, 10.0, 0.8) == 0.0


def test_a_log_gives_its_restart_with_the_settling_of_the_controllers_lag():
    from operator_controller import ControllerParameters
    from operator_controller.applied import settle_time_s

    from actuator_bringup.controller_log import restarted_in_log_s
    lag = ControllerParameters().lag
    # The second freeze resumes 2.203 s after t0; a step from 1.0 s starts over there.
    assert restarted_in_log_s(LOG, T0_NS, lag, 1.0, 5.0) == pytest.approx(
        2.203412772 + settle_time_s(lag) - 1.0)
    assert restarted_in_log_s('', T0_NS, lag, 1.0, 5.0) == 0.0
