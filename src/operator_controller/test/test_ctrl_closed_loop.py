"""Headless acceptance (issue 3, "What it must show") with the plant_sim dynamics, no ROS.

Reference 3.0 rad, regulator lag + tube delay + bending dynamics (plant_sim
defaults), dead zone 2 kPa (compensated by the nominal model), 0.1 s camera,
measurement noise 0.005 rad, true E off by -20 %, 0, +20 %. Metrics on the
TRUE angle (plant_sim.metrics.step_metrics).
"""

import warnings

import numpy as np
import pytest

from actuator_model import TABLE1
from operator_controller import BaselinePI, ControllerParameters, OperatorController
from operator_controller.stability import spectral_radius

plant_sim = pytest.importorskip('plant_sim.dynamics')
from plant_sim.closed_loop import run_closed_loop  # noqa: E402
from plant_sim.dynamics import PlantParameters, PlantSimulator  # noqa: E402
from plant_sim.metrics import step_metrics  # noqa: E402

DEAD = TABLE1.replace(dead_zone_pa=2000.0)
NOMINAL_E = TABLE1.youngs_modulus_pa
SHIPPED = ControllerParameters(actuator=DEAD)


def _run(controller, e_factor, seed, reference=3.0, duration=4.0, noise=0.005):
    true = DEAD.replace(youngs_modulus_pa=NOMINAL_E * e_factor)
    plant = PlantSimulator(PlantParameters(actuator=true, noise_std_rad=noise, seed=seed))
    with warnings.catch_warnings():
        warnings.simplefilter('ignore')  # plant_sim warns if the true plant saturates
        res = run_closed_loop(plant, controller, reference, duration, camera_period_s=0.1)
    return res, step_metrics(res.time_s, res.angle_true_rad, reference, res.pressure_pa)


@pytest.mark.parametrize('seed', [1, 2])
@pytest.mark.parametrize('e_factor', [0.8, 1.0, 1.2])
def test_operator_controller_meets_the_step_specification(e_factor, seed):
    ctrl = OperatorController(SHIPPED)
    res, m = _run(ctrl, e_factor, seed)
    assert m.settling_time_s <= 1.5, m
    assert m.overshoot_fraction <= 0.05, m
    assert m.steady_state_error_rad <= 0.01, m
    assert np.all(res.command_pa >= SHIPPED.p_min_pa)
    assert np.all(res.command_pa <= SHIPPED.max_pressure_pa)
    assert np.all(res.pressure_pa <= SHIPPED.max_pressure_pa + 1e-6)


@pytest.mark.parametrize('e_factor', [0.8, 1.0, 1.2])
def test_baseline_pi_is_stable_and_inside_limits(e_factor):
    params = SHIPPED.replace(mode='pi')
    res, m = _run(BaselinePI(params), e_factor, 1)
    assert np.isfinite(m.settling_time_s) and m.steady_state_error_rad <= 0.01, m
    assert np.all((res.command_pa >= 0.0) & (res.command_pa <= params.max_pressure_pa))


def test_paper_tracking_gains_with_positive_k_do_not_move():
    """K = 1 m^2/Pa as printed: the sampled inner loop adds (r~ - N^-1(y))/K ~ 1e-6 Pa."""
    ctrl = OperatorController(SHIPPED.replace(k_m2_per_pa=1.0, kp=1e-4, ki_per_s=11.0))
    res, _ = _run(ctrl, 1.0, 1, duration=2.0, noise=0.0)
    assert np.max(res.angle_true_rad) < 0.05  # never leaves the dead zone's edge


@pytest.mark.parametrize('e_factor', [0.8, 1.0, 1.2])
@pytest.mark.parametrize('angle', [0.5, 1.0, 2.0, 3.0, 4.0, 5.0])
def test_shipped_gains_locally_stable_over_the_range(e_factor, angle):
    """Linearised sampled loop (plant lag, delay, bending) at the operating angle."""
    true = DEAD.replace(youngs_modulus_pa=NOMINAL_E * e_factor)
    assert spectral_radius(SHIPPED, angle, true) < 0.9


def test_experiment_gains_of_the_paper_are_unstable():
    """kp = 10: the proportional path alone has loop gain ~10 across a one-sample delay."""
    params = SHIPPED.replace(kp=10.0, ki_per_s=0.25, k_ratio=1.0)
    assert min(spectral_radius(params, a, DEAD) for a in (0.5, 1.0, 2.0, 3.0)) > 1.0


def test_linearised_model_agrees_with_the_simulation():
    """Small step around 3 rad: decay per sample from the sim ~ spectral radius."""
    ctrl = OperatorController(SHIPPED.replace(kp=0.05, ki_per_s=2.8))
    true = DEAD.replace(youngs_modulus_pa=NOMINAL_E)
    plant = PlantSimulator(PlantParameters(actuator=true, noise_std_rad=0.0,
                                           initial_pressure_pa=13200.0))
    res = run_closed_loop(plant, ctrl, 3.0, 3.0)
    err = np.abs(res.angle_true_rad - 3.0)[5:25]
    decay = np.exp(np.polyfit(np.arange(err.size), np.log(np.maximum(err, 1e-12)), 1)[0])
    rho = spectral_radius(SHIPPED, 3.0, true)
    assert decay == pytest.approx(rho, abs=0.08)


def test_lag_model_defaults_are_plant_sim_defaults():
    from operator_controller.stability import LagModel
    lag, plant = LagModel(), PlantParameters()
    for name in ('regulator_time_constant_s', 'tube_delay_s', 'natural_frequency_rad_s',
                 'damping_ratio', 'internal_step_s'):
        assert getattr(lag, name) == getattr(plant, name), name
