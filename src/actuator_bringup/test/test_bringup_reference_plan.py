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

"""What the runner publishes: reachable maximum, staircase levels, refusals (pure)."""

import math

import pytest

from actuator_bringup.reference_plan import (RAMP_PUBLISH_S, REACH_MARGIN_RAD, loop_parameters,
                                             plan_reference, reach)
from actuator_bringup.scenario import ScenarioError, load_scenario
from actuator_model import TABLE1, critical_pressure_pa
from plant_sim.dynamics import PlantParameters, PlantSimulator

E_NOMINAL = TABLE1.youngs_modulus_pa


def true_angle(pressure_pa, e_factor=1.0, static_model='bellows'):
    actuator = TABLE1.replace(youngs_modulus_pa=e_factor * E_NOMINAL, dead_zone_pa=2000.0)
    plant = PlantSimulator(PlantParameters(actuator=actuator, static_model=static_model))
    return plant.static_angle_rad(pressure_pa)


def clamp_pa():
    """p_dead + 0.95 p_crit of the nominal model, computed here from actuator_model."""
    nominal = TABLE1.replace(dead_zone_pa=2000.0)
    return 2000.0 + 0.95 * critical_pressure_pa(nominal)


def test_the_nominal_staircase_tops_out_where_the_true_plant_stops():
    plan = plan_reference(load_scenario('staircase'))
    limit = true_angle(clamp_pa()) - REACH_MARGIN_RAD
    assert plan.reach.top_rad == pytest.approx(math.floor(limit * 100) / 100)   # 4.41
    assert plan.reach.pressure_pa == pytest.approx(clamp_pa())
    assert plan.requested == (0.5, 1.0, 2.0, 3.0, 4.0, plan.reach.top_rad, 2.5, 0.5)
    assert plan.left_out == () and plan.schedule.levels_rad == plan.requested
    assert plan.schedule.step_times_s == tuple(i * 3.0 for i in range(8))
    text = plan.describe()
    assert "the controller's clamp" in text and '4.41 rad' in text and 'true plant' in text


def test_the_stand_in_refuses_above_its_own_reach_so_the_runner_never_publishes_it():
    scenario = load_scenario('staircase_stand_in')
    params = loop_parameters(scenario)
    plan = plan_reference(scenario, params)
    # Its linear model reaches less than the true plant at the clamp: it limits the staircase.
    assert plan.reach.top_rad == math.floor(params.controller.max_reference_rad * 100) / 100
    assert 3.0 < plan.reach.top_rad < 4.0
    assert plan.left_out == (4,)                        # 4 rad: the previous level is held
    assert plan.schedule.levels_rad[3:6] == (3.0, 3.0, plan.reach.top_rad)
    assert max(plan.schedule.levels_rad) <= params.controller.max_reference_rad
    assert "the controller's model limits it" in plan.describe()


@pytest.mark.parametrize('factor, left_out', [(0.8, ()), (1.2, (4,))])
def test_the_true_stiffness_moves_the_maximum(factor, left_out):
    scenario = load_scenario('staircase')
    params = loop_parameters(scenario, youngs_modulus_pa=factor * E_NOMINAL)
    plan = plan_reference(scenario, params)
    assert plan.left_out == left_out
    assert all(level <= plan.reach.top_rad for level in plan.schedule.levels_rad)
    if factor == 1.2:   # E x1.2 holds 3.11 rad at the clamp
        assert plan.reach.top_rad == pytest.approx(
            math.floor((true_angle(clamp_pa(), 1.2) - REACH_MARGIN_RAD) * 100) / 100)
    else:               # a soft plant goes further: the controller's own limit binds
        assert plan.reach.top_rad == math.floor(params.controller.max_reference_rad * 100) / 100


def test_a_step_above_the_reach_is_refused_with_the_maximum():
    scenario = load_scenario('paper').replace(reference_rad=4.6)
    with pytest.raises(ScenarioError, match=r'reference 4.6 rad is above the reachable maximum '
                                            r'4.41 rad'):
        plan_reference(scenario)
    exact = load_scenario('robust_exact')
    with pytest.raises(ScenarioError, match='exact moment balance'):
        plan_reference(exact.replace(reference_rad=3.0))   # E x1.2 exact: 2.57 rad at the clamp
    assert plan_reference(exact).reference_rad == 2.5


def test_a_lower_plant_cap_is_the_limit_in_force_and_is_named():
    scenario = load_scenario('staircase')
    scenario = scenario.replace(plant={**scenario.plant, 'safety_cap_pa': 10000.0})
    limits = reach(loop_parameters(scenario))
    assert limits.pressure_pa == 10000.0
    assert limits.top_rad == pytest.approx(
        math.floor((true_angle(10000.0) - REACH_MARGIN_RAD) * 100) / 100)
    assert "the plant's regulator maximum / safety cap" in limits.describe()
    lower = scenario.replace(controller={'mode': 'operator', 'p_max_pa': 8000.0},
                             plant=load_scenario('staircase').plant)
    assert 'its p_max_pa' in reach(loop_parameters(lower)).describe()


def test_on_a_bench_only_the_controller_limits():
    params = loop_parameters(load_scenario('staircase'))
    limits = reach(params, bench=True)
    assert math.isinf(limits.true_max_rad)
    assert limits.top_rad == math.floor(params.controller.max_reference_rad * 100) / 100
    assert 'not known' in limits.describe()


def test_invalid_parameters_are_refused_with_the_packages_reason():
    scenario = load_scenario('staircase')
    with pytest.raises(ScenarioError, match='k_ratio'):
        loop_parameters(scenario.replace(controller={'mode': 'operator', 'k_ratio': 0.5}))
    with pytest.raises(ScenarioError, match='static_model'):
        loop_parameters(scenario, static_model='linear')


def test_the_controller_gets_the_camera_period_as_the_runner_passes_it():
    scenario = load_scenario('staircase')
    params = loop_parameters(scenario.replace(plant={**scenario.plant, 'camera_rate_hz': 30.0}))
    assert params.camera_rate_hz == 30.0
    assert params.controller.sample_period_s == pytest.approx(1.0 / 30.0)


def test_value_and_change_times_of_each_kind():
    stair = plan_reference(load_scenario('staircase'))
    assert stair.value(0.0) == 0.5 and stair.value(2.99) == 0.5 and stair.value(3.0) == 1.0
    assert stair.next_change_s(0.0) == 3.0 and stair.next_change_s(3.0) == 6.0
    assert math.isinf(stair.next_change_s(21.1))
    ramp = plan_reference(load_scenario('robust_exact'))
    assert ramp.value(0.0) == 0.0 and ramp.value(3.0) == pytest.approx(1.25)
    assert ramp.value(6.5) == 2.5
    assert ramp.next_change_s(1.01) == pytest.approx(1.01 - 1.01 % RAMP_PUBLISH_S
                                                     + RAMP_PUBLISH_S)
    assert math.isinf(ramp.next_change_s(6.0))
    step = plan_reference(load_scenario('paper'))
    assert step.value(0.0) == step.value(5.0) == 3.0 and math.isinf(step.next_change_s(0.0))
