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

"""The regulator driver's decisions (pure): parameters, clamping, timeout, resend."""

import math

import pytest

from actuator_drivers.regulator import (SPECS, RegulatorLogic, build_regulator_config)
from actuator_drivers.calibration import RegulatorCalibration
from actuator_model.limits import NOMINAL_RATED_PRESSURE_PA

DEFAULTS = {spec.name: spec.default for spec in SPECS}
CAL = RegulatorCalibration()


def logic(timeout_s=0.5, resend_s=0.1):
    return RegulatorLogic(CAL, timeout_s, resend_s)


def test_defaults_are_the_itv0010_and_a_dry_run():
    config = build_regulator_config(DEFAULTS)
    assert config.backend == 'dry_run'
    # The ITV0010 calibration with the node's pressure limit: the nominal rated one.
    assert config.calibration == CAL.replace(safety_cap_pa=NOMINAL_RATED_PRESSURE_PA)
    assert config.command_timeout_s == 0.5 and config.tick_s == pytest.approx(0.1)
    assert config.options.watchdog_ms == 500


def test_every_parameter_has_a_description_and_numbers_a_range():
    for spec in SPECS:
        assert spec.description
        if isinstance(spec.default, (int, float)) and not isinstance(spec.default, bool):
            assert spec.min_value is not None and spec.max_value is not None, spec.name


def test_the_timer_is_fine_enough_for_a_short_timeout():
    config = build_regulator_config(dict(DEFAULTS, command_timeout_s=0.1,
                                         firmware_watchdog_ms=0))
    assert config.tick_s == pytest.approx(0.02)


@pytest.mark.parametrize('changes, word', [
    ({'firmware_watchdog_ms': 150}, 'firmware_watchdog_ms'),
    ({'signal_offset': 6.0}, 'signal_offset'),
    ({'retry_initial_s': 5.0, 'retry_max_s': 1.0}, 'max_s'),
])
def test_inconsistent_parameters_are_refused_with_the_reason(changes, word):
    with pytest.raises(ValueError, match=word):
        build_regulator_config(dict(DEFAULTS, **changes))


def test_a_command_is_sent_at_once_and_resent_on_schedule():
    state = logic()
    assert state.current.counts == 0  # starts safe
    action = state.command(30e3, now_s=10.0)
    assert action.event is None and action.setpoint.pressure_pa == 30e3
    state.mark_sent(10.0)
    assert state.tick(10.05) is None
    resend = state.tick(10.11)
    assert resend.event == 'resend' and resend.setpoint.pressure_pa == 30e3


def test_commands_are_clamped_and_counted():
    state = logic()
    assert state.command(90e3, 0.0).setpoint.pressure_pa == 60e3
    assert state.command(-1.0, 0.1).setpoint.pressure_pa == 0.0
    assert state.clamped == 2


@pytest.mark.parametrize('bad', [math.nan, math.inf, -math.inf])
def test_non_finite_commands_are_ignored_and_do_not_feed_the_timeout(bad):
    state = logic(timeout_s=0.5)
    state.command(20e3, 0.0)
    state.mark_sent(0.0)
    assert state.command(bad, 0.4) is None and state.ignored == 1
    assert state.current.pressure_pa == 20e3
    assert state.tick(0.5).event == 'timeout'  # 0.5 s after the last *finite* command


def test_timeout_falls_to_zero_once_and_the_next_command_resumes():
    state = logic(timeout_s=0.5)
    state.command(40e3, 0.0)
    state.mark_sent(0.0)
    assert state.tick(0.45).event == 'resend'
    state.mark_sent(0.45)
    action = state.tick(0.5)
    assert action.event == 'timeout' and action.setpoint.counts == 0 and state.timed_out
    state.mark_sent(0.5)
    assert state.tick(0.55) is None and state.tick(0.61).event == 'resend'  # no 2nd timeout
    assert state.tick(0.62).setpoint.counts == 0
    resumed = state.command(10e3, 1.0)
    assert resumed.event == 'resumed' and not state.timed_out


def test_nothing_times_out_before_the_first_command():
    state = logic(timeout_s=0.5)
    assert state.tick(100.0).event == 'resend' and state.current.counts == 0


def test_force_zero_until_the_next_command():
    state = logic()
    state.command(40e3, 0.0)
    assert state.force_zero().setpoint.counts == 0 and state.current.pressure_pa == 0.0
    assert state.command(5e3, 0.1).setpoint.pressure_pa == 5e3
