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

"""The predictor: exact bending transition, delays, and the step response of the linear chain."""

import math

import numpy as np
import pytest
import scipy.linalg
import scipy.signal
from numpy.testing import assert_allclose

from actuator_model import TABLE1, pressure_from_angle
from operator_controller import BellowsModel, HookeModel, LagModel, PlantPredictor
from operator_controller.predictor import bending_transition

DEAD = TABLE1.replace(dead_zone_pa=2000.0)


@pytest.mark.parametrize('zeta', [0.3, 0.7, 1.0, 1.6])
@pytest.mark.parametrize('step', [1e-3, 5e-3, 0.1])
def test_bending_transition_is_the_matrix_exponential(zeta, step):
    lag = LagModel(natural_frequency_rad_s=30.0, damping_ratio=zeta)
    a = np.array([[0.0, 1.0], [-900.0, -60.0 * zeta]])
    assert_allclose(np.array(bending_transition(lag, step)).reshape(2, 2),
                    scipy.linalg.expm(a * step), rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize('latency', [0.0, 0.009, 0.035])
def test_step_response_of_the_linear_chain_matches_lsim(latency):
    """Hooke model (linear static law): delay + lag + bending = one transfer function."""
    lag = LagModel()
    model = HookeModel(DEAD)
    pred = PlantPredictor(model, lag, latency_s=latency)
    pred.reset(DEAD.dead_zone_pa)  # at the edge of the dead zone: linear from here
    u = DEAD.dead_zone_pa + 5000.0
    pred.command(u)
    t = np.arange(1, 61) * 0.01
    angles = []
    for _ in t:
        pred.advance(0.01)
        angles.append(pred.angle_rad)
    tau, wn, zeta = lag.regulator_time_constant_s, lag.natural_frequency_rad_s, lag.damping_ratio
    system = scipy.signal.lti([wn * wn], np.polymul([tau, 1.0], [1.0, 2 * zeta * wn, wn * wn]))
    delay = latency + lag.tube_delay_s
    fine = np.linspace(0.0, 0.6, 6001)
    _, y, _ = scipy.signal.lsim(system, np.ones_like(fine), fine)
    expected = model.slope_rad_per_pa_value * 5000.0 * np.interp(t - delay, fine, y, left=0.0)
    # 5 ms substeps with the mean static angle per substep: within 0.2 % of the step.
    assert_allclose(angles, expected, atol=2e-3 * expected[-1])
    assert np.all(np.asarray(angles)[t < delay - 1e-9] == 0.0)


def test_finer_substeps_converge():
    coarse = PlantPredictor(BellowsModel(DEAD), latency_s=0.01, max_substep_s=0.005)
    fine = PlantPredictor(BellowsModel(DEAD), latency_s=0.01, max_substep_s=0.0002)
    for pred in (coarse, fine):
        pred.command(12000.0)
        for _ in range(4):
            pred.advance(0.1)
            pred.command(9000.0)
    assert coarse.angle_rad == pytest.approx(fine.angle_rad, abs=2e-4)


def test_reset_is_at_rest_and_commands_wait_for_the_delay():
    pred = PlantPredictor(BellowsModel(DEAD), LagModel(tube_delay_s=0.02), latency_s=0.01)
    p3 = float(pressure_from_angle(3.0, DEAD))
    pred.reset(p3)
    assert pred.angle_rad == pytest.approx(3.0, rel=1e-12)
    assert pred.static_angle_rad == pytest.approx(pred.angle_rad)
    pred.command(2000.0)
    pred.advance(0.029)
    assert pred.pressure_pa == pytest.approx(p3)  # not yet arrived
    pred.advance(0.002)
    assert pred.pressure_pa < p3 and pred.setpoint_pa == 2000.0
    assert pred.time_s == pytest.approx(0.031)
    with pytest.raises(ValueError, match='duration_s'):
        pred.advance(-1.0)
    with pytest.raises(ValueError, match='latency_s'):
        PlantPredictor(BellowsModel(DEAD), latency_s=math.nan)


def test_lag_model_is_validated():
    with pytest.raises(ValueError, match='regulator_time_constant_s'):
        LagModel(regulator_time_constant_s=0.0)
    with pytest.raises(ValueError, match='tube_delay_s'):
        LagModel(tube_delay_s=-0.01)
