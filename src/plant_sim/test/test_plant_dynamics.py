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

"""PlantSimulator: regulator lag and delay, static angle, saturation, bad commands, seeds."""

import math
import warnings

import numpy as np
import pytest
from numpy.testing import assert_allclose

from actuator_model import (TABLE1, angle_from_pressure, critical_angle_rad,
                            critical_pressure_pa)
from plant_sim.dynamics import PlantParameters, PlantSaturationWarning, PlantSimulator


@pytest.mark.parametrize('tau_s, delay_s', [(0.05, 0.02), (0.1, 0.0), (0.02, 0.035)])
def test_plant_regulator_step_matches_first_order_with_delay(tau_s, delay_s):
    params = PlantParameters(regulator_time_constant_s=tau_s, tube_delay_s=delay_s)
    plant = PlantSimulator(params)
    step_pa = 8000.0
    plant.set_command(step_pa)
    times, pressures = [], []
    for _ in range(300):
        plant.advance(1e-3)
        times.append(plant.time_s)
        pressures.append(plant.pressure_pa)
    t = np.array(times)
    expected = np.where(t > delay_s, step_pa * (1.0 - np.exp(-(t - delay_s) / tau_s)), 0.0)
    assert_allclose(pressures, expected, atol=1e-6 * step_pa)


@pytest.mark.parametrize('dead_zone_pa, command_pa', [(0.0, 5000.0), (2000.0, 5000.0),
                                                      (2000.0, 1500.0), (3000.0, 14000.0)])
def test_plant_steady_state_is_model_angle_of_effective_pressure(dead_zone_pa, command_pa):
    actuator = TABLE1.replace(dead_zone_pa=dead_zone_pa, youngs_modulus_pa=0.8e6)
    plant = PlantSimulator(PlantParameters(actuator=actuator))
    plant.set_command(command_pa)
    plant.advance(3.0)
    assert_allclose(plant.pressure_pa, command_pa, rtol=1e-9)
    assert_allclose(plant.angle_rad, angle_from_pressure(command_pa, actuator), rtol=1e-6,
                    atol=1e-9)
    assert abs(plant.angular_velocity_rad_s) < 1e-6


def test_plant_second_order_response_overshoots_as_its_damping_says():
    zeta = 0.3
    plant = PlantSimulator(PlantParameters(damping_ratio=zeta, regulator_time_constant_s=1e-4,
                                           tube_delay_s=0.0))
    plant.set_command(6000.0)
    final = angle_from_pressure(6000.0, TABLE1)
    peak = 0.0
    for _ in range(1000):
        plant.advance(1e-3)
        peak = max(peak, plant.angle_rad)
    expected = math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))
    assert_allclose((peak - final) / final, expected, rtol=0.02)


def test_plant_above_critical_pressure_holds_theta_crit_and_warns_once():
    plant = PlantSimulator(PlantParameters())
    p_crit = critical_pressure_pa(TABLE1)
    plant.set_command(p_crit * 1.5)
    with pytest.warns(PlantSaturationWarning, match='theta_crit'):
        plant.advance(2.0)
    assert plant.saturated and plant.saturation_warned
    assert_allclose(plant.angle_rad, critical_angle_rad(TABLE1), rtol=1e-6)
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        plant.advance(1.0)  # no second warning
    assert_allclose(plant.angle_rad, critical_angle_rad(TABLE1), rtol=1e-9)


def test_plant_warning_goes_to_the_given_callback():
    messages = []
    plant = PlantSimulator(PlantParameters(), on_warning=messages.append)
    plant.set_command(30e3)
    plant.advance(1.0)
    plant.advance(1.0)
    assert len(messages) == 1


@pytest.mark.parametrize('bad', [math.nan, math.inf, -math.inf, 'abc', None])
def test_plant_non_finite_command_is_ignored_and_setpoint_kept(bad):
    plant = PlantSimulator(PlantParameters())
    plant.set_command(5000.0)
    status = plant.set_command(bad)
    assert status.ignored and not status.clamped
    assert plant.command_pa == 5000.0
    plant.advance(1.0)
    assert_allclose(plant.pressure_pa, 5000.0, rtol=1e-6)


@pytest.mark.parametrize('command, expected', [(-100.0, 0.0), (80e3, 60e3), (1e9, 60e3),
                                               (12e3, 12e3)])
def test_plant_commands_are_clamped_to_regulator_and_safety_cap(command, expected):
    plant = PlantSimulator(PlantParameters())
    status = plant.set_command(command)
    assert status.setpoint_pa == expected and plant.command_pa == expected
    assert status.clamped == (command != expected)


def test_plant_regulator_max_below_cap_is_the_limit():
    plant = PlantSimulator(PlantParameters(regulator_max_pa=20e3))
    assert plant.set_command(50e3).setpoint_pa == 20e3


def test_plant_same_seed_same_run_and_reset_repeats():
    def run(seed):
        plant = PlantSimulator(PlantParameters(noise_std_rad=0.01, seed=seed))
        out = []
        for k in range(50):
            plant.set_command(200.0 * k)
            plant.advance(0.01)
            out.append((plant.angle_rad, plant.measure_angle_rad()))
        return np.array(out)
    assert_allclose(run(3), run(3), rtol=0, atol=0)
    assert not np.allclose(run(3)[:, 1], run(4)[:, 1])
    plant = PlantSimulator(PlantParameters(noise_std_rad=0.01, seed=1))
    first = [plant.measure_angle_rad() for _ in range(3)]
    plant.reset()
    assert [plant.measure_angle_rad() for _ in range(3)] == first


def test_plant_advance_in_pieces_equals_one_call():
    a, b = PlantSimulator(PlantParameters()), PlantSimulator(PlantParameters())
    a.set_command(9000.0)
    b.set_command(9000.0)
    a.advance(0.5)
    for _ in range(50):
        b.advance(0.01)
    assert a.time_s == b.time_s
    assert a.angle_rad == b.angle_rad and a.pressure_pa == b.pressure_pa


@pytest.mark.parametrize('field, value', [('regulator_time_constant_s', 0.0),
                                          ('internal_step_s', 2e-3), ('damping_ratio', -1.0),
                                          ('tube_delay_s', math.nan), ('noise_std_rad', -0.1),
                                          ('regulator_max_pa', -5.0)])
def test_plant_bad_parameters_raise_naming_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        PlantParameters(**{field: value})


def test_plant_negative_duration_raises():
    with pytest.raises(ValueError, match='duration_s'):
        PlantSimulator(PlantParameters()).advance(-1.0)


def test_plant_retune_keeps_state_and_uses_new_parameters():
    plant = PlantSimulator(PlantParameters())
    plant.set_command(9000.0)
    plant.advance(1.0)
    angle, pressure, time_s = plant.angle_rad, plant.pressure_pa, plant.time_s
    stiffer = TABLE1.replace(youngs_modulus_pa=2 * TABLE1.youngs_modulus_pa)
    plant.retune(PlantParameters(actuator=stiffer, safety_cap_pa=8000.0))
    assert (plant.angle_rad, plant.pressure_pa, plant.time_s) == (angle, pressure, time_s)
    assert plant.command_pa == 8000.0  # clamped to the new cap
    plant.advance(3.0)
    assert_allclose(plant.angle_rad, angle_from_pressure(8000.0, stiffer), rtol=1e-6)
    with pytest.raises(ValueError, match='internal_step_s'):
        plant.retune(PlantParameters(internal_step_s=5e-4))


# --- static_model='exact': the exact moment balance of eqs. (5)-(9) as the true plant ---

def test_plant_exact_table_matches_the_exact_balance_directly():
    from actuator_model import angle_from_pressure_exact
    from plant_sim.dynamics import CONTACT_ANGLE_RAD, exact_static_table
    for e_pa in (0.768e6, 0.96e6, 1.152e6):
        actuator = TABLE1.replace(youngs_modulus_pa=e_pa, dead_zone_pa=1500.0)
        table = exact_static_table(actuator.replace(dead_zone_pa=0.0))
        assert_allclose(angle_from_pressure_exact(table.contact_pressure_pa,
                                                  actuator.replace(dead_zone_pa=0.0)),
                        CONTACT_ANGLE_RAD, rtol=1e-9)
        plant = PlantSimulator(PlantParameters(actuator=actuator, static_model='exact'))
        rng = np.random.default_rng(int(e_pa))
        # Random pressures plus the middles of table intervals (the worst place for
        # linear interpolation), from inside the dead zone up to the contact pressure.
        p_eff = np.concatenate([rng.uniform(0.0, table.contact_pressure_pa, 60),
                                (np.arange(0, 2048, 97) + 0.5) * table.step_pa])
        p = p_eff + actuator.dead_zone_pa
        expected = angle_from_pressure_exact(p, actuator)
        got = np.array([plant.static_angle_rad(float(x)) for x in p])
        assert_allclose(got, expected, rtol=1e-4, atol=1e-6)
        assert plant.static_angle_rad(1000.0) == 0.0  # inside the dead zone


@pytest.mark.parametrize('command_pa', [3000.0, 8000.0, 13000.0, 18000.0, 22000.0])
def test_plant_exact_steady_state_is_the_exact_balance(command_pa):
    from actuator_model import angle_from_pressure_exact
    actuator = TABLE1.replace(dead_zone_pa=2000.0)
    plant = PlantSimulator(PlantParameters(actuator=actuator, static_model='exact'))
    plant.set_command(command_pa)
    plant.advance(3.0)
    assert_allclose(plant.pressure_pa, command_pa, rtol=1e-9)
    assert_allclose(plant.angle_rad, angle_from_pressure_exact(command_pa, actuator),
                    rtol=1e-5, atol=1e-6)
    assert not plant.saturated
    # 18 and 22 kPa are above p_dead + p_crit of eq. (10) (16.6 kPa): the exact
    # balance still has a solution there, and it is below eq. (10)'s at every pressure.
    if command_pa - 2000.0 < critical_pressure_pa(actuator):
        assert plant.angle_rad < angle_from_pressure(command_pa, actuator)


def test_plant_exact_is_held_at_two_pi_beyond_contact_and_warns_once():
    from plant_sim.dynamics import CONTACT_ANGLE_RAD
    messages = []
    plant = PlantSimulator(PlantParameters(actuator=TABLE1.replace(dead_zone_pa=2000.0),
                                           static_model='exact'), on_warning=messages.append)
    limit_pa, limit_rad = plant.static_limit
    assert limit_rad == CONTACT_ANGLE_RAD
    assert_allclose(limit_pa, 2000.0 + 24584.0, rtol=1e-4)  # Table 1, docs/plant_sim.md
    assert plant.set_command(80e3).setpoint_pa == 60e3  # the safety cap still applies
    plant.advance(3.0)
    assert plant.saturated and len(messages) == 1 and '2 pi' in messages[0]
    assert_allclose(plant.angle_rad, CONTACT_ANGLE_RAD, rtol=1e-9)
    plant.advance(1.0)
    assert len(messages) == 1


def test_plant_static_model_is_validated_and_retune_switches_it():
    from actuator_model import angle_from_pressure_exact
    with pytest.raises(ValueError, match='static_model'):
        PlantParameters(static_model='hooke')
    assert PlantParameters().static_model == 'bellows'
    plant = PlantSimulator(PlantParameters())
    plant.set_command(9000.0)
    plant.advance(2.0)
    assert_allclose(plant.angle_rad, angle_from_pressure(9000.0, TABLE1), rtol=1e-6)
    plant.retune(plant.params.replace(static_model='exact'))
    plant.advance(2.0)
    assert_allclose(plant.angle_rad, angle_from_pressure_exact(9000.0, TABLE1), rtol=1e-5)
