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

"""The controller node's fail-safe state machines, without ROS: gate, grace, watchdog."""

import math

import pytest

from actuator_model import TABLE1, critical_angle_rad
from operator_controller.node_parameters import SPECS, build_parameters, plausible_angle_limit_rad
from operator_controller.supervisor import (IGNORED, IMPLAUSIBLE, NONFINITE, RESUME, START, STEP,
                                            Supervisor, reject_message)

THETA_CRIT = critical_angle_rad(TABLE1)


def make(watchdog_s=0.5, grace_s=10.0, limit_rad=THETA_CRIT + 0.5):
    sup = Supervisor(watchdog_s, grace_s, limit_rad)
    assert sup.check(0.0) is None  # the first tick starts the grace period
    return sup


def test_plausible_limit_is_theta_crit_plus_the_margin():
    values = {spec.name: spec.default for spec in SPECS}
    values['angle_margin_rad'] = 0.25
    params = build_parameters(values)
    assert plausible_angle_limit_rad(params, values) == pytest.approx(THETA_CRIT + 0.25, abs=1e-12)
    assert THETA_CRIT == pytest.approx(5.718, abs=1e-3)  # docs/controller.md, Table 1


@pytest.mark.parametrize('angle, verdict', [
    (math.nan, NONFINITE), (math.inf, NONFINITE), (-math.inf, NONFINITE),
    (1e307, IMPLAUSIBLE), (-1e307, IMPLAUSIBLE), (-1e10, IMPLAUSIBLE),
    (THETA_CRIT + 0.5 + 1e-9, IMPLAUSIBLE), (-(THETA_CRIT + 0.5 + 1e-9), IMPLAUSIBLE),
    (THETA_CRIT + 0.5, None), (-(THETA_CRIT + 0.5), None), (0.0, None), (-0.01, None),
    (3.0, None)])
def test_gate_rejects_what_no_camera_can_honestly_report(angle, verdict):
    assert make().check_angle(angle) == verdict


def test_rejected_angles_are_counted_and_never_feed_the_watchdog():
    sup = make(watchdog_s=0.5)
    assert sup.angle(1.0, 1.0) == START
    sup.step_done()
    for k, bad in enumerate((1e307, -1e307, -1e10, math.nan, math.inf)):
        assert sup.angle(bad, 1.1 + 0.1 * k) in (IMPLAUSIBLE, NONFINITE)
    assert (sup.implausible, sup.nonfinite, sup.accepted) == (3, 2, 1)
    assert sup.check(1.49) is None
    event = sup.check(1.5)  # 0.5 s after the last PLAUSIBLE angle, although bad ones kept coming
    assert event.kind == 'watchdog' and '0 Pa' in event.message
    assert sup.state == 'safe' and sup.watchdog_trips == 1
    assert sup.check(2.0) is None  # once


def test_watchdog_counts_only_from_the_first_angle():
    sup = make(watchdog_s=0.5, grace_s=10.0)
    # far beyond the watchdog timeout: discovery may take that long
    for t in (0.5, 1.0, 5.0, 9.99):
        assert sup.check(t) is None
    assert sup.state == 'waiting' and sup.watchdog_trips == 0
    assert sup.angle(0.0, 9.995) == START  # the first command is the controller's
    sup.step_done()
    assert sup.angle(0.1, 10.1) == STEP
    sup.step_done()
    assert sup.check(10.59) is None and sup.check(10.6).kind == 'watchdog'


def test_no_angle_within_the_grace_period_goes_safe_once_and_then_starts_fresh():
    sup = make(grace_s=2.0)
    assert sup.check(1.99) is None
    event = sup.check(2.0)
    assert event.kind == 'no_angle' and 'startup_grace_s 2 s' in event.message
    assert sup.state == 'safe' and sup.startup_timeouts == 1 and sup.watchdog_trips == 0
    assert sup.check(30.0) is None  # once; and no watchdog without an angle
    # The controller never ran: the first angle starts it from reset, not from a track.
    assert sup.angle(0.2, 31.0) == START


def test_grace_counts_from_the_first_tick_not_from_construction():
    # With use_sim_time the clock reads 0 until /clock arrives, then jumps.
    sup = Supervisor(0.5, 2.0, 6.0)
    assert sup.check(1000.0) is None and sup.check(1001.9) is None
    assert sup.check(1002.0).kind == 'no_angle'


def test_after_a_watchdog_trip_the_first_angle_resumes():
    sup = make()
    sup.angle(1.0, 0.1)
    sup.step_done()
    assert sup.check(0.6).kind == 'watchdog'
    assert sup.angle(1.0, 3.0) == RESUME
    sup.step_done()
    assert sup.state == 'running' and sup.angle(1.0, 3.1) == STEP


def test_a_failed_step_is_safe_at_once_and_the_next_angle_resumes():
    sup = make()
    sup.angle(1.0, 0.1)
    sup.step_done()
    assert sup.angle(1.0, 0.2) == STEP
    sup.step_failed('ValueError: integral must be finite')
    assert sup.state == 'safe' and sup.step_failures == 1 and sup.level() == 'ERROR'
    assert 'integral must be finite' in sup.reason
    assert sup.angle(1.0, 0.3) == RESUME
    # A first step that fails: the controller never ran, so it starts fresh again.
    fresh = make()
    assert fresh.angle(1.0, 0.1) == START
    fresh.step_failed('x')
    assert fresh.angle(1.0, 0.2) == START


def test_after_stop_nothing_is_stepped():
    sup = make()
    sup.angle(1.0, 0.1)
    sup.stop()
    assert sup.angle(1.0, 0.2) == IGNORED and sup.check(100.0) is None
    assert sup.state == 'stopped'


def test_levels_and_values_for_diagnostics():
    sup = make(grace_s=1.0)
    assert sup.level() == 'OK' and sup.values()['state'] == 'waiting'
    sup.check(1.0)
    values = sup.values()
    assert sup.level() == 'WARN' and values['startup_timeouts'] == 1
    assert set(values) >= {'watchdog_trips', 'angles_rejected_nonfinite',
                           'angles_rejected_implausible', 'control_step_failures'}


@pytest.mark.parametrize('name, value, text', [
    ('watchdog_timeout_s', 0.0, 'command timeout'), ('startup_grace_s', -1.0, 'startup_grace_s'),
    ('angle_limit_rad', math.nan, 'angle_limit_rad')])
def test_bad_configuration_is_refused_with_its_name(name, value, text):
    sup = make()
    with pytest.raises(ValueError, match=text):
        setattr(sup, name, value)


def test_reject_message_names_value_and_limit():
    assert '1e+307' in reject_message(IMPLAUSIBLE, 1e307, 3, 6.2) and '6.2 rad' in \
        reject_message(IMPLAUSIBLE, 1e307, 3, 6.2)
    assert 'non-finite' in reject_message(NONFINITE, math.nan, 1, 6.2)
