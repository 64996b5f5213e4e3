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

"""AppliedMonitor: do the commands reach an applier (pure, no rclpy)."""

import math

import pytest

from operator_controller.applied import (BACK, LOST, REPORT_SLACK_S, STEP, WAITING,
                                         AppliedMonitor)

TAU_S, DELAY_S, SETTLE_S = 0.05, 0.02, 0.46
PLANT, OUT = 'plant/pressure', 'actuator/pressure_out'


def monitor():
    m = AppliedMonitor(TAU_S, DELAY_S, SETTLE_S, stale_s=0.3, immediate_topics=(OUT,))
    m.graph(1, {PLANT: 1})
    return m


def chamber_pa(command_pa, since_s):
    """Return the nominal regulator's answer to a step to command_pa at t = 0, since_s later."""
    return command_pa * (1.0 - math.exp(-max(since_s - DELAY_S, 0.0) / TAU_S))


def test_an_applier_that_follows_lets_the_controller_step():
    m = monitor()
    m.commanded(13e3, 0.0)
    for k in range(1, 20):
        t = 0.1 * k
        m.reported(PLANT, chamber_pa(13e3, t - 0.003), t)   # sampled 3 ms before it arrives
        assert m.check(t) == STEP, (t, m.reason)
    assert m.expected_pa(2.0) == pytest.approx(13e3)


def test_a_plant_that_stays_at_0_pa_is_lost_within_the_slack_and_back_after_settling():
    m = monitor()
    m.reported(PLANT, 0.0, 0.0)
    assert m.check(0.0) == STEP              # at rest at 0 Pa, as commanded so far
    m.commanded(13e3, 0.01)
    m.reported(PLANT, 0.0, 0.11)             # within REPORT_SLACK_S: may be a late applier
    assert m.check(0.11) == STEP
    m.reported(PLANT, 0.0, 0.31)             # not followed, however late
    assert m.check(0.31) == LOST and '0 Pa where the commands give' in m.reason
    assert m.lost_events == 1
    t = 0.31
    m.commanded(0.0, t)                      # the node sends the safe pressure meanwhile
    while True:
        t += 0.1
        m.reported(PLANT, 0.0, t)
        verdict = m.check(t)
        if verdict != WAITING:
            break
        m.commanded(0.0, t)
    assert verdict == BACK and m.check(t + 0.1) in (STEP, LOST)
    assert SETTLE_S <= t - 0.31 <= SETTLE_S + REPORT_SLACK_S + 0.35   # settled at 0 Pa
    assert m.applied_pa() == 0.0


def test_no_subscriber_or_stale_reports_are_not_applied():
    m = monitor()
    m.graph(0, {PLANT: 1})
    assert m.check(0.0) == LOST and 'nothing subscribes' in m.reason
    m = monitor()
    m.reported(PLANT, 0.0, 0.0)
    assert m.check(0.2) == STEP
    assert m.check(0.6) == LOST and 'no applied pressure on plant/pressure' in m.reason


def test_a_publisher_that_never_reported_and_no_reporter_at_all_count_as_applied():
    m = monitor()
    m.graph(1, {PLANT: 1, 'actuator/pressure_measured': 1})
    assert m.check(5.0) == STEP             # declared, never published: a driver without sensor
    m.graph(1, {})
    assert m.check(9.0) == STEP             # only the matched subscription is known


def test_a_drivers_report_of_what_it_sent_is_compared_with_the_commands_themselves():
    m = monitor()
    m.graph(1, {OUT: 1})
    m.commanded(11e3, 1.0)
    m.reported(OUT, 11e3 - 20.0, 1.002)      # at once, DAC rounding below the command
    assert m.check(1.002) == STEP
    m.reported(OUT, 0.0, 1.3)                # a restarted driver sending its own 0 Pa
    assert m.check(1.3) == LOST


@pytest.mark.parametrize('name, value', [('time_constant_s', -1.0), ('settle_s', math.nan)])
def test_bad_configuration_raises_with_the_name(name, value):
    kwargs = dict(time_constant_s=TAU_S, delay_s=DELAY_S, settle_s=SETTLE_S)
    kwargs[name] = value
    with pytest.raises(ValueError, match=name):
        AppliedMonitor(**kwargs)


def test_holds_says_whether_every_reporting_applier_is_at_a_pressure():
    m = monitor()
    assert not m.reporting() and m.holds(13e3, 0.0)   # nobody reports: nothing better known
    m.reported(PLANT, 12.5e3, 1.0)
    assert m.reporting()
    assert m.holds(13e3, 1.0)                # within 1 kPa + 10 %
    assert not m.holds(13e3 + 3e3, 1.0)
    assert not m.holds(12.5e3, 1.6)          # stale
