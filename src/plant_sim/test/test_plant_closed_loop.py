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

"""run_closed_loop timing contract and step_metrics definitions."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from actuator_model import TABLE1, pressure_from_angle
from plant_sim.closed_loop import run_closed_loop
from plant_sim.dynamics import PlantParameters, PlantSimulator
from plant_sim.metrics import StepMetrics, format_table, step_metrics


class Recorder:
    """Open-loop 'controller': a fixed command; records what it was given."""

    def __init__(self, command_pa):
        self.command_pa = command_pa
        self.calls = []
        self.resets = 0

    def reset(self):
        self.resets += 1
        self.calls = []

    def update(self, angle_rad, reference_rad):
        self.calls.append((angle_rad, reference_rad))
        return self.command_pa


class IntegralController:
    def __init__(self, gain_pa_per_rad_s):
        self.gain = gain_pa_per_rad_s

    def reset(self):
        self.command = 0.0

    def update(self, angle_rad, reference_rad):
        self.command += self.gain * 0.1 * (reference_rad - angle_rad)
        return self.command


def test_plant_closed_loop_rows_and_one_sample_delay():
    plant = PlantSimulator(PlantParameters())
    ctrl = Recorder(6000.0)
    result = run_closed_loop(plant, ctrl, lambda t: 0.5 * t, duration_s=1.0,
                             camera_period_s=0.1)
    assert ctrl.resets == 1
    assert result.time_s.shape == (11,)
    assert_allclose(result.time_s, np.arange(11) * 0.1, atol=1e-12)
    assert_allclose(result.reference_rad, 0.5 * result.time_s)
    assert_allclose(result.command_pa, 6000.0)
    # The first sample sees the plant at rest; the command only acts afterwards.
    assert result.angle_true_rad[0] == 0.0 and result.pressure_pa[0] == 0.0
    assert result.pressure_pa[1] > 0.0
    assert_allclose(plant.time_s, 1.0)
    assert_allclose([c[0] for c in ctrl.calls], result.angle_measured_rad)


def test_plant_closed_loop_integral_control_reaches_reference_with_dead_zone():
    actuator = TABLE1.replace(dead_zone_pa=2000.0, youngs_modulus_pa=0.96e6 * 1.2)
    plant = PlantSimulator(PlantParameters(actuator=actuator, noise_std_rad=0.005, seed=2))
    result = run_closed_loop(plant, IntegralController(3000.0), 3.0, duration_s=12.0)
    metrics = step_metrics(result.time_s, result.angle_true_rad, result.reference_rad,
                           result.pressure_pa)
    assert metrics.steady_state_error_rad < 0.02
    assert metrics.dead_time_s > 0.1  # the dead zone delays the first motion
    assert_allclose(result.pressure_pa[-1], pressure_from_angle(3.0, actuator), rtol=0.01)


def test_plant_metrics_of_a_first_order_response():
    tau, ref = 0.5, 2.0
    t = np.linspace(0.0, 10.0, 100001)
    y = ref * (1.0 - np.exp(-t / tau))
    m = step_metrics(t, y, ref, pressure_pa=1000.0 * y)
    assert_allclose(m.dead_time_s, -tau * math.log(0.98), rtol=1e-3)
    assert_allclose(m.rise_time_s, tau * math.log(9.0), rtol=1e-3)
    assert_allclose(m.settling_time_s, -tau * math.log(0.02), rtol=1e-3)
    assert m.overshoot_fraction == 0.0
    assert_allclose(m.iae_rad_s, ref * tau * (1 - math.exp(-10 / tau)), rtol=1e-4)
    assert m.steady_state_error_rad < 1e-6
    assert_allclose(m.peak_pressure_pa, 1000.0 * y.max())


def test_plant_metrics_overshoot_negative_step_and_never_settling():
    t = np.linspace(0.0, 5.0, 5001)
    y = -1.0 * (1.0 - np.exp(-2 * t) * np.cos(4 * t))
    m = step_metrics(t, y, -1.0)
    peak = np.max(-y)
    assert_allclose(m.overshoot_fraction, peak - 1.0, rtol=1e-9)
    assert m.overshoot_fraction > 0.1
    never = step_metrics(t, 0.5 * np.ones_like(t) * (t > 1), 1.0)
    assert never.settling_time_s == math.inf and math.isnan(never.rise_time_s)
    assert_allclose(never.steady_state_error_rad, 0.5)
    assert math.isnan(never.peak_pressure_pa)


def test_plant_metrics_skip_non_finite_samples_and_pre_step_data():
    t = np.linspace(-1.0, 5.0, 6001)
    y = np.where(t < 0, 0.0, 1.0 - np.exp(-np.maximum(t, 0) / 0.3))
    clean = step_metrics(t, y, 1.0)
    holes = y.copy()
    holes[::7] = np.nan
    gappy = step_metrics(t, holes, 1.0)
    assert_allclose(gappy.rise_time_s, clean.rise_time_s, rtol=1e-3)
    assert_allclose(gappy.settling_time_s, clean.settling_time_s, rtol=1e-3)
    assert_allclose(clean.rise_time_s, 0.3 * math.log(9.0), rtol=1e-3)


def test_plant_metrics_reject_mismatched_input():
    with pytest.raises(ValueError, match='same length'):
        step_metrics([0, 1, 2], [0, 1], 1.0)
    with pytest.raises(ValueError, match='t >= 0'):
        step_metrics([-2, -1], [0, 1], 1.0)


def test_plant_format_table_lists_every_case():
    m = StepMetrics(0.3, 1.2, math.inf, 0.05, 0.01, 2.5, 12000.0)
    table = format_table({'operator': m, 'pi': m})
    lines = table.splitlines()
    assert len(lines) == 4 and lines[2].startswith('| operator |')
    assert 'never' in lines[2] and '12.00' in lines[2] and '5.0' in lines[2]


class Constant:
    def __init__(self, command_pa):
        self.command_pa = command_pa

    def reset(self):
        pass

    def update(self, angle_rad, reference_rad):
        return self.command_pa


@pytest.mark.parametrize('latency', [0.007, 0.02, 0.15])
def test_plant_closed_loop_latency_delays_the_command_exactly(latency):
    """Every command reaches the plant latency later: the pressure trace shifts by it."""
    def trace(lat):
        plant = PlantSimulator(PlantParameters())
        res = run_closed_loop(plant, Constant(8000.0), 0.0, 0.5, camera_period_s=0.001,
                              command_latency_s=lat)
        return res.pressure_pa
    ideal, late = trace(0.0), trace(latency)
    shift = int(round(latency / 0.001))
    assert_allclose(late[shift:], ideal[:-shift], rtol=0, atol=1e-9)
    assert np.all(late[:shift + 1] == 0.0)


def test_plant_closed_loop_default_latency_and_odd_rates():
    from plant_sim.closed_loop import DEFAULT_COMMAND_LATENCY_S
    assert DEFAULT_COMMAND_LATENCY_S == 0.009
    plant = PlantSimulator(PlantParameters())
    res = run_closed_loop(plant, Constant(5000.0), 0.0, 1.0, camera_period_s=1 / 30)
    assert res.time_s.size == 31
    # 30 Hz samples lie on the 1 ms grid, at most half a step off k / 30 s.
    assert np.max(np.abs(res.time_s - np.arange(31) / 30)) <= 0.0005 + 1e-12
    with pytest.raises(ValueError, match='command_latency_s'):
        run_closed_loop(plant, Constant(0.0), 0.0, 1.0, command_latency_s=-0.001)
