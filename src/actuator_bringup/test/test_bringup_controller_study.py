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

"""Headless closed loop of the three controllers on plant_sim (deterministic: fixed seeds).

The main job's staircase acceptance measured headless with the DDS latency
(the benchmark reports the figures; these bounds are the specification
itself, which a deterministic simulation either meets or not), the paper
loop's known failures, and the predictor against plant_sim.
"""

import math
import warnings

import numpy as np
import pytest

from actuator_bringup import controller_study as study
from operator_controller import (ControllerParameters, LagModel, InverseAdaptiveController,
                                 PaperLoopController)
from operator_controller.stability import spectral_radius
from plant_sim.closed_loop import run_closed_loop
from plant_sim.dynamics import PlantParameters, PlantSimulator
from plant_sim.staircase import counted_steps, worst_step

NOMINAL = study.NOMINAL
OPERATOR = study.CASES['operator']


@pytest.mark.parametrize('rate, factors', [(10.0, (0.8, 1.0, 1.2)), (30.0, (0.8, 1.0, 1.2)),
                                           (100.0, (1.2,))])
def test_operator_meets_the_staircase_acceptance_headless(rate, factors):
    for factor in factors:
        run = study.run_case(OPERATOR, factor, rate)
        settle, over, sse = worst_step(run.steps)
        counted = counted_steps(run.steps)
        # E x1.2 cannot hold 4 rad and the maximum under the clamp: 6 of 8 steps count.
        assert len(counted) == {0.8: 8, 1.0: 7, 1.2: 6}[factor]
        assert settle <= study.ACCEPT_SETTLING_S[rate], (rate, factor, run.steps)
        assert over <= study.ACCEPT_OVERSHOOT and sse <= study.ACCEPT_SSE_RAD, run.steps
        assert np.all((run.result.command_pa >= 0.0)
                      & (run.result.command_pa <= OPERATOR.max_pressure_pa))


@pytest.mark.parametrize('factor', [0.8, 1.0, 1.2])
def test_operator_worst_step_beats_the_pi_and_the_stand_in(factor):
    operator = worst_step(study.run_case(OPERATOR, factor).steps)
    pi = worst_step(study.run_case(study.CASES['pi'], factor).steps)
    stand_in = study.run_case(study.CASES['stand_in'], factor)
    # Worst step: the operator's settles in less than half the PI's worst time and within
    # the specification; the PI's worst step does not (settling > 2 s, see the report).
    assert operator[0] < 0.5 * pi[0] and operator[1] <= study.ACCEPT_OVERSHOOT
    assert pi[0] > 2.0
    assert operator[1] < worst_step(stand_in.steps)[1]
    # The stand-in's own linear model reaches 3.65 rad at the clamp: it refuses 4 and 4.43.
    assert stand_in.refused == (4, 5)


def test_refused_levels_keep_the_previous_one():
    sched = study.nominal_schedule()
    accepted = study.accepted_schedule(OPERATOR.replace(p_max_pa=12000.0), sched)
    top = OPERATOR.replace(p_max_pa=12000.0).max_reference_rad
    assert 2.5 < top < 3.0 and all(level <= top for level in accepted.levels_rad)
    assert accepted.levels_rad == (0.5, 1.0, 2.0, 2.0, 2.0, 2.0, 2.5, 0.5)


def test_predictor_agrees_with_plant_sim():
    """The controller's model of the lag, run on its own commands, against the real simulator."""
    params = OPERATOR.replace(initial_stiffness_ratio=1.0, assumed_latency_s=0.009)
    ctrl = InverseAdaptiveController(params)
    plant = PlantSimulator(PlantParameters(actuator=NOMINAL))
    predicted = []

    class Recording:
        def reset(self):
            ctrl.reset()

        def update(self, angle, reference):
            command = ctrl.update(angle, reference)
            predicted.append(ctrl.predicted_angle_rad)
            return command
    res = run_closed_loop(plant, Recording(), study.nominal_schedule(2.0), 15.9,
                          command_latency_s=0.009)
    error = np.abs(np.array(predicted) - res.angle_true_rad)
    # The largest differences are in the fastest motion (2.5 -> 0.5 rad, about 11 rad/s):
    # plant_sim drives its bending with the static angle of the pressure at the start of
    # each 1 ms step, half a step late; at rest the two agree to round-off.
    assert np.max(error) < 0.01 and np.median(error) < 1e-5


def test_lag_model_defaults_are_plant_sim_defaults():
    lag, plant = LagModel(), PlantParameters()
    for name in ('regulator_time_constant_s', 'tube_delay_s', 'natural_frequency_rad_s',
                 'damping_ratio', 'internal_step_s'):
        assert getattr(lag, name) == getattr(plant, name), name


# --- the paper's loop, sampled literally (PaperLoopController) -------------------------

PAPER = ControllerParameters(mode='paper_loop', actuator=NOMINAL)


def _step(controller, e_factor=1.0, reference=3.0, duration=4.0, noise=0.005, seed=1, **plant):
    true = study.true_actuator(e_factor)
    sim = PlantSimulator(PlantParameters(actuator=true, noise_std_rad=noise, seed=seed, **plant))
    with warnings.catch_warnings():
        warnings.simplefilter('ignore')
        return run_closed_loop(sim, controller, reference, duration)


def test_paper_tracking_gains_with_positive_k_do_not_move():
    """K = 1 m^2/Pa as printed: the sampled inner loop adds (r~ - N^-1(y))/K ~ 1e-6 Pa."""
    res = _step(PaperLoopController(PAPER.replace(k_m2_per_pa=1.0, kp=1e-4, ki_per_s=11.0)),
                duration=2.0, noise=0.0)
    assert np.max(res.angle_true_rad) < 0.05  # never leaves the dead zone's edge


def test_experiment_gains_of_the_paper_are_unstable():
    """With kp = 10: the proportional path alone has loop gain ~10 across a one-sample delay."""
    params = PAPER.replace(kp=10.0, ki_per_s=0.25, k_ratio=1.0)
    assert min(spectral_radius(params, a, NOMINAL) for a in (0.5, 1.0, 2.0, 3.0)) > 1.0


def test_paper_loop_linearisation_agrees_with_the_simulation():
    """Small step around 3 rad: decay per sample from the sim ~ spectral radius."""
    res = _step(PaperLoopController(PAPER), noise=0.0, duration=3.0,
                initial_pressure_pa=13200.0)
    err = np.abs(res.angle_true_rad - 3.0)[5:25]
    decay = np.exp(np.polyfit(np.arange(err.size), np.log(np.maximum(err, 1e-12)), 1)[0])
    rho = spectral_radius(PAPER, 3.0, NOMINAL, latency_s=0.009)
    assert decay == pytest.approx(rho, abs=0.08)


def test_paper_loop_fails_the_staircase():
    """In the paper's structure the staircase overshoots (4 -> max at E x0.8)."""
    settle, over, _ = worst_step(study.run_case(PAPER, 0.8).steps)
    assert over > 0.2 or not math.isfinite(settle)
