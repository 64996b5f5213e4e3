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

"""Headless closed loop of the study's controllers on plant_sim (deterministic: fixed seeds).

The study's schedule and refusals, the paper loop's known failures, and the
lag model's defaults against plant_sim's (the benchmark reports the
staircase figures).
"""

import math
import warnings

import numpy as np
import pytest

from actuator_bringup import controller_study as study
from operator_controller import ControllerParameters, LagModel, PaperLoopController
from operator_controller.stability import spectral_radius
from plant_sim.closed_loop import run_closed_loop
from plant_sim.dynamics import PlantParameters, PlantSimulator
from plant_sim.staircase import worst_step

NOMINAL = study.NOMINAL
OPERATOR = study.CASES['operator']


def test_refused_levels_keep_the_previous_one():
    sched = study.nominal_schedule()
    accepted = study.accepted_schedule(OPERATOR.replace(p_max_pa=12000.0), sched)
    top = OPERATOR.replace(p_max_pa=12000.0).max_reference_rad
    assert 2.5 < top < 3.0 and all(level <= top for level in accepted.levels_rad)
    assert accepted.levels_rad == (0.5, 1.0, 2.0, 2.0, 2.0, 2.0, 2.5, 0.5)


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
    res = _step(PaperLoopController(PAPER.replace(K=1.0, kp=1e-4, ki=11.0)),
                duration=2.0, noise=0.0)
    assert np.max(res.angle_true_rad) < 0.05  # never leaves the dead zone's edge


def test_experiment_gains_of_the_paper_are_unstable():
    """With kp = 10: the proportional path alone has loop gain ~10 across a one-sample delay."""
    params = PAPER.replace(kp=10.0, ki=0.25, k_ratio=1.0)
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
