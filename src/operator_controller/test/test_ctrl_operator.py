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

"""The InverseAdaptiveController (the former default): structure (fixed point of Fig. 7),
estimate, refusal, tracking.
"""

import math

import numpy as np
import pytest

from actuator_model import TABLE1, angle_from_pressure, pressure_from_angle
from operator_controller import (BellowsModel, ControllerParameters, InverseAdaptiveController,
                                 Operators, PlantPredictor, check_reference,
                                 deadbeat_k_m2_per_pa)
from operator_controller.stability import closed_loop_matrix, spectral_radius

DEAD = TABLE1.replace(dead_zone_pa=2000.0)
OP = ControllerParameters(mode='inverse_adaptive', actuator=DEAD)
NEUTRAL = OP.replace(initial_stiffness_ratio=1.0)


def _true(factor):
    return DEAD.replace(youngs_modulus_pa=factor * DEAD.youngs_modulus_pa)


@pytest.mark.parametrize('k_ratio', [0.6, 1.0, 3.0])
@pytest.mark.parametrize('v', [0.5, 2.0, 4.0])
def test_fig7_inner_loop_solved_on_the_model_is_the_shipped_command(k_ratio, v):
    """Iterating u = B^-1(N^-1(v) - A(N(D^-1(u)))) on the nominal static plant converges to
    D(N^-1(v)) for any contracting K (Bezout identity): the shipped command with g = 1.
    """
    ops = Operators(DEAD, k_ratio * deadbeat_k_m2_per_pa(DEAD, v))
    u = DEAD.dead_zone_pa
    for _ in range(200):
        u = float(ops.b_inv(ops.n_inv(v) - ops.a_op(ops.n_op(ops.d_inv(u)))))
    ctrl = InverseAdaptiveController(NEUTRAL)
    assert u == pytest.approx(ctrl.feedforward_pa(v), rel=1e-9)
    assert ctrl.update(0.0, v) == pytest.approx(float(pressure_from_angle(v, DEAD)), rel=1e-12)


def _run_family(factor, levels, period_s=0.1, dwell_s=1.5):
    """The true plant is of the model's family with exactly the modelled lag and latency."""
    params = OP.replace(period_s=period_s)
    ctrl = InverseAdaptiveController(params)
    plant = PlantPredictor(BellowsModel(_true(factor)), params.lag, params.assumed_latency_s)
    angles = []
    for level in levels:
        trace = []
        for _ in range(int(round(dwell_s / period_s))):
            u = ctrl.update(plant.angle_rad, level)
            plant.command(u)
            plant.advance(period_s)
            trace.append(plant.angle_rad)
        angles.append(np.array(trace))
    return ctrl, angles


@pytest.mark.parametrize('factor', [0.8, 1.0, 1.2])
@pytest.mark.parametrize('period_s', [0.1, 1 / 30, 0.01])
def test_a_plant_of_the_family_is_tracked_and_identified(factor, period_s):
    ctrl, (first, second) = _run_family(factor, (2.0, 3.0), period_s)
    for level, trace in ((2.0, first), (3.0, second)):
        assert trace[-1] == pytest.approx(level, abs=2e-3)
    assert np.max(first) <= 2.0 * 1.01  # the softest prior: approach from below
    assert np.max(second) <= 3.0 + 0.01
    # Two levels separate the stiffness from the offset.
    assert ctrl.stiffness_ratio == pytest.approx(factor, rel=0.02)
    assert abs(ctrl.offset_pa) < 0.02 * 9000.0


def test_reference_refusal_gives_the_reachable_maximum():
    top = OP.max_reference_rad
    assert top == pytest.approx(float(angle_from_pressure(OP.max_pressure_pa, DEAD)), rel=1e-12)
    assert check_reference(OP, top) == top
    with pytest.raises(ValueError, match=f'reachable maximum {top:.4f} rad.*15.90 kPa'):
        check_reference(OP, top + 0.01)
    lower = OP.replace(p_max_pa=12000.0)
    assert lower.max_reference_rad == pytest.approx(float(angle_from_pressure(12000.0, DEAD)))
    with pytest.raises(ValueError, match='reachable maximum'):
        InverseAdaptiveController(lower).update(0.0, 3.5)
    hooke = OP.replace(design_model='hooke_fit')
    assert hooke.max_reference_rad < top  # the stand-in's own (linear) model reaches less
    with pytest.raises(ValueError, match='>= 0'):
        check_reference(OP, -0.1)


@pytest.mark.parametrize('angle', [1.0, 3.0])
def test_track_is_bumpless(angle):
    ctrl = InverseAdaptiveController(OP)
    command = float(pressure_from_angle(angle, _true(1.1)))  # what a stiffer plant needs
    ctrl.track(command, angle, angle)
    assert ctrl.stiffness_ratio == pytest.approx(1.1, rel=1e-9)
    assert ctrl.update(angle, angle) == pytest.approx(command, rel=1e-9)


def test_reset_restarts_like_a_fresh_controller():
    ctrl, _ = _run_family(1.2, (3.0,))
    ctrl.reset()
    assert ctrl.update(0.0, 3.0) == pytest.approx(InverseAdaptiveController(OP).update(0.0, 3.0))
    ctrl.track(0.0, 0.0, 3.0)  # at 0 Pa nothing is learnt: g keeps its value
    assert ctrl.stiffness_ratio == pytest.approx(OP.initial_stiffness_ratio)


def test_saturated_command_leaves_no_memory():
    ctrl = InverseAdaptiveController(OP)
    commands = [ctrl.update(1.0, 4.4) for _ in range(50)]  # actuator stuck at 1 rad
    assert max(commands) == pytest.approx(OP.max_pressure_pa) and min(commands) >= 0.0
    assert ctrl.saturated
    # The estimate concludes "much stiffer" but stays inside its range.
    assert 0.6 <= ctrl.stiffness_ratio <= 1.5 and abs(ctrl.offset_pa) <= 3000.0
    # The command is the inverse of the estimated plant at the reference, at once.
    assert ctrl.update(1.0, 1.0) == pytest.approx(ctrl.feedforward_pa(1.0))
    assert not ctrl.saturated


def test_elapsed_time_and_sample_period():
    ctrl = InverseAdaptiveController(OP)
    ctrl.update(0.0, 1.0)
    ctrl.update(0.0, 1.0, dt_s=0.05)
    assert ctrl.predictor.time_s == pytest.approx(0.05)
    assert ctrl.set_sample_period(0.01) is True
    ctrl.update(0.0, 1.0)
    assert ctrl.predictor.time_s == pytest.approx(0.06)
    assert ctrl.set_sample_period(0.5) is False and ctrl.period_s == 0.5
    with pytest.raises(ValueError, match='dt_s must be > 0'):
        ctrl.update(0.0, 1.0, dt_s=0.0)
    with pytest.raises(ValueError, match='angle must be finite'):
        ctrl.update(math.inf, 1.0)
    with pytest.raises(ValueError, match="needs mode 'inverse_adaptive'"):
        InverseAdaptiveController(OP.replace(mode='pi'))


def test_estimated_reachable_maximum_follows_the_stiffness():
    ctrl, _ = _run_family(1.2, (1.0, 2.5), dwell_s=3.0)
    # A 20 % stiffer plant reaches at 15.9 kPa what the model reaches at 2 + 13.9 / 1.2 kPa.
    expected = float(angle_from_pressure(2000.0 + (OP.max_pressure_pa - 2000.0) / 1.2, DEAD))
    assert ctrl.estimated_reachable_max_rad == pytest.approx(expected, rel=0.01)


@pytest.mark.parametrize('factor', [0.8, 1.0, 1.2])
def test_linearised_loop_decouples_when_the_lag_is_known(factor):
    """Matched lag and latency: eigenvalues = the two plants' and 1 - H K of the estimate."""
    m = closed_loop_matrix(OP, 3.0, _true(factor), latency_s=OP.assumed_latency_s)
    eig = np.linalg.eigvals(m)
    ctrl = InverseAdaptiveController(OP)
    ctrl.estimator.g = 1.0 / factor
    u_eff = float(pressure_from_angle(3.0, _true(factor))) - 2000.0
    k_g, k_b = ctrl.estimator.steady_gain(u_eff, ctrl.model.slope_pa_per_rad(3.0), OP.period_s)
    kappa = u_eff * k_g + k_b  # H K: how far one sample moves the prediction
    assert np.min(np.abs(eig - (1.0 - kappa))) < 1e-9
    assert np.max(np.abs(eig)) == pytest.approx(max(1.0 - kappa, math.exp(-0.1 / 0.05)),
                                                rel=1e-6)


@pytest.mark.parametrize('latency', [0.0, 0.035])
@pytest.mark.parametrize('angle', [0.5, 3.0, 4.4])
def test_linearised_loop_stays_stable_with_the_wrong_latency(latency, angle):
    for factor in (0.8, 1.2):
        assert spectral_radius(OP, angle, _true(factor), latency_s=latency) < 0.9


@pytest.mark.parametrize('mode, extra', [
    ('inverse_adaptive', {'stiffness_ratio', 'offset_pa', 'predicted_angle_rad',
                          'estimated_reachable_max_rad'}),
    ('operator', {'integral_pa', 'rest_pairs'}),
    ('paper_loop', {'k_m2_per_pa'}), ('pi', set())])
def test_state_values_say_what_each_law_knows(mode, extra):
    from operator_controller.controller import make_controller, state_values
    ctrl = make_controller(ControllerParameters(mode=mode, actuator=DEAD))
    ctrl.update(0.0, 3.0)
    values = state_values(ctrl)
    assert set(values) == {'mode', 'saturated'} | extra and values['mode'] == mode
    if mode == 'inverse_adaptive':

        assert values['stiffness_ratio'] == ctrl.stiffness_ratio == pytest.approx(0.8)
        assert values['estimated_reachable_max_rad'] == ctrl.estimated_reachable_max_rad
        assert state_values(ctrl, 4.4)['reference_reachable'] is True  # prior E x0.8
        ctrl.estimator.set_estimate(1.0 / 1.2)  # a stiff actuator holds 3.11 rad at the clamp
        assert state_values(ctrl, 3.0)['reference_reachable'] is True
        assert state_values(ctrl, 4.0)['reference_reachable'] is False
