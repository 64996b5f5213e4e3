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

"""Pressure -> regulator signal -> DAC counts (pure): defaults, clamping, quantisation, fit."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from actuator_drivers.calibration import (SAFETY_CAP_PA, RegulatorCalibration,
                                          fit_signal_line)

ITV = RegulatorCalibration()  # ITV0010, 0-5 V over 0-100 kPa, 12-bit DAC over 0-5 V


@pytest.mark.parametrize('pressure_pa, signal_v, counts', [
    (0.0, 0.0, 0),
    (10e3, 0.5, 410),      # 0.5 / 5 * 4095 = 409.5 -> 410 (half to even)
    (50e3, 2.5, 2048),     # 2047.5 -> 2048
    (60e3, 3.0, 2457),     # the safety cap: 3 V
])
def test_itv0010_default_line(pressure_pa, signal_v, counts):
    setpoint = ITV.setpoint(pressure_pa)
    assert setpoint.signal == pytest.approx(signal_v, abs=1e-12)
    assert setpoint.counts == counts and not setpoint.clamped
    assert setpoint.sent_pa == pytest.approx(counts / 4095 * 100e3, rel=1e-12)
    assert abs(setpoint.sent_pa - pressure_pa) <= 0.5 * 100e3 / 4095 + 1e-9  # half a code


@pytest.mark.parametrize('requested, expected', [
    (-5e3, 0.0), (-1e-9, 0.0), (60e3 + 1e-6, 60e3), (1e9, 60e3), (80e3, 60e3)])
def test_commands_are_clamped_to_zero_and_the_cap(requested, expected):
    setpoint = ITV.setpoint(requested)
    assert setpoint.pressure_pa == expected and setpoint.clamped
    assert setpoint.requested_pa == requested
    assert setpoint.sent_pa <= SAFETY_CAP_PA


def test_a_regulator_with_a_smaller_range_than_the_cap_is_clamped_to_its_range():
    small = ITV.replace(rated_max_pa=50e3, signal_gain_per_pa=5.0 / 50e3)
    assert small.max_pressure_pa == 50e3
    assert small.setpoint(55e3).pressure_pa == 50e3
    assert small.setpoint(55e3).counts == 4095


def test_rounding_never_takes_the_pressure_over_the_cap():
    shifted = ITV.replace(signal_offset=0.1)  # 60 kPa -> 3.1 V -> 2538.9 counts
    setpoint = shifted.setpoint(60e3)
    assert setpoint.counts == 2538  # 2539 would ask for 60 002 Pa
    assert setpoint.sent_pa <= 60e3 < shifted.pressure_of_counts(2539)


def test_signal_is_clamped_to_what_the_regulator_accepts():
    narrow = ITV.replace(signal_max=2.0)  # a mis-set gain: 60 kPa would need 3 V
    setpoint = narrow.setpoint(60e3)
    assert setpoint.signal == 2.0 and setpoint.sent_pa == pytest.approx(40e3, rel=1e-3)


def test_current_loop_4_to_20_ma():
    loop = RegulatorCalibration(signal_unit='mA', signal_offset=4.0,
                                signal_gain_per_pa=16.0 / 100e3, signal_min=4.0,
                                signal_max=20.0, dac_signal_at_zero=0.0,
                                dac_signal_at_full_scale=20.0)
    assert loop.zero().signal == 4.0 and loop.zero().counts == 819  # 4/20 * 4095 = 819
    assert loop.setpoint(60e3).signal == pytest.approx(13.6)
    assert loop.zero().sent_pa == pytest.approx(0.0, abs=5.0)


def test_inverse_undoes_forward_within_half_a_code():
    pressures = np.linspace(0.0, 60e3, 97)
    sent = np.array([ITV.setpoint(p).sent_pa for p in pressures])
    assert_allclose(sent, pressures, rtol=0, atol=0.5 * 100e3 / 4095 + 1e-9)
    codes = [ITV.setpoint(p).counts for p in pressures]
    assert codes == sorted(codes)  # monotonic


def test_measured_pressure_from_adc_counts():
    assert ITV.measured_pa(0) == 0.0
    assert ITV.measured_pa(1023) == pytest.approx(100e3)
    offset = ITV.replace(monitor_offset_pa=-500.0, monitor_gain_pa_per_count=50.0)
    assert offset.measured_pa(10) == pytest.approx(0.0)


@pytest.mark.parametrize('bad', [math.nan, math.inf, -math.inf, None, '1'])
def test_non_finite_commands_are_refused(bad):
    with pytest.raises(ValueError, match='finite'):
        ITV.setpoint(bad)


@pytest.mark.parametrize('changes, word', [
    ({'signal_gain_per_pa': 0.0}, 'signal_gain_per_pa'),
    ({'signal_gain_per_pa': -1e-5}, 'signal_gain_per_pa'),
    ({'signal_offset': -0.5}, 'signal_offset'),
    ({'signal_max': 0.0}, 'signal_max'),
    ({'dac_bits': 0}, 'dac_bits'),
    ({'dac_bits': 12.0}, 'dac_bits'),
    ({'dac_signal_at_full_scale': 0.0}, 'dac_signal_at_full_scale'),
    ({'dac_signal_at_zero': 1.0}, 'DAC range'),
    ({'safety_cap_pa': 70e3}, 'safety_cap_pa'),
    ({'rated_max_pa': 0.0}, 'rated_max_pa'),
    ({'signal_unit': 'bar'}, 'signal_unit'),
    ({'monitor_gain_pa_per_count': math.nan}, 'monitor_gain_pa_per_count'),
])
def test_inconsistent_calibrations_are_refused_with_the_name(changes, word):
    with pytest.raises(ValueError, match=word):
        ITV.replace(**changes)


def test_fit_recovers_a_known_line_from_noisy_gauge_readings():
    rng = np.random.default_rng(3)
    signals = np.linspace(0.2, 3.0, 15)
    truth_offset, truth_gain = 0.05, 4.9 / 100e3  # signal = 0.05 V + 4.9e-5 V/Pa * p
    pressures = (signals - truth_offset) / truth_gain + rng.normal(0.0, 100.0, signals.size)
    line = fit_signal_line(signals, pressures)
    assert line.signal_offset == pytest.approx(truth_offset, abs=0.01)
    assert line.signal_gain_per_pa == pytest.approx(truth_gain, rel=0.01)
    assert 50.0 < line.rms_residual_pa < 150.0


@pytest.mark.parametrize('signals, pressures, word', [
    ([1.0], [1e3], 'two'), ([1.0, 1.0], [1e3, 2e3], 'equal'),
    ([1.0, 2.0], [2e3, 1e3], 'falls'), ([1.0, math.nan], [1e3, 2e3], 'finite')])
def test_fit_refuses_data_it_cannot_fit(signals, pressures, word):
    with pytest.raises(ValueError, match=word):
        fit_signal_line(signals, pressures)


@pytest.mark.parametrize('bad', [True, '5.0', None, math.nan])
def test_a_calibration_figure_must_be_a_finite_real(bad):
    with pytest.raises(ValueError, match='signal_max must be a finite number'):
        RegulatorCalibration(signal_max=bad)


def test_numpy_numbers_make_the_same_calibration():
    numpy_made = RegulatorCalibration(signal_max=np.float32(5.0), signal_offset=np.int64(0))
    for pressure_pa in (0.0, 30_000.0, 60_000.0, 90_000.0):
        assert numpy_made.setpoint(pressure_pa) == ITV.setpoint(pressure_pa)
