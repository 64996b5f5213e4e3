"""Grip force estimator: free noise floor, contact hysteresis, calibration, the 10 % target."""

import math

import numpy as np
import pytest

from actuator_model import TABLE1
from actuator_model.grip import free_effective_pressure_pa, head_on_disc
from operator_controller.grip_estimator import GripEstimatorParameters, GripForceEstimator
from plant_sim.dynamics import PlantParameters, PlantSimulator

L = TABLE1.length_m
NOMINAL = GripEstimatorParameters().actuator


def test_free_samples_on_the_model_curve_stay_within_the_noise_floor():
    rng = np.random.default_rng(4)
    est = GripForceEstimator()
    sigma = est.params.angle_noise_std_rad
    forces, floors = [], []
    for theta in np.linspace(0.0, 4.0, 200):   # a static sweep, 0.2 rad/s at 10 Hz
        pressure = NOMINAL.dead_zone_pa + free_effective_pressure_pa(theta, NOMINAL)
        e = est.update(theta + sigma * rng.standard_normal(), pressure, 0.1)
        if theta >= 0.3:
            forces.append(e.force_n)
            floors.append(e.noise_std_n)
            assert not e.contact
    forces, floors = np.array(forces), np.array(floors)
    assert np.all(np.abs(forces) < 4.0 * floors)
    assert floors.max() < 1e-5   # the documented floor: about 5 uN (5 mrad, 10 Hz)
    assert est.params.contact_on_n > 10 * floors.max()


def test_contact_hysteresis_and_arming():
    p = GripEstimatorParameters(calibrate=False, on_samples=2)
    est = GripForceEstimator(p)
    theta = 1.0
    free = NOMINAL.dead_zone_pa + free_effective_pressure_pa(theta, NOMINAL)
    per_newton = 1.0 / est.update(theta, free + 1.0, 0.1).force_n  # Pa per N
    est.reset()

    def at(force_n):
        return est.update(theta, free + force_n * per_newton, 10.0).contact  # 10 s: no lag

    assert not at(0.0)
    assert not at(1.5 * p.contact_on_n)          # one sample above: not yet (on_samples = 2)
    assert at(1.5 * p.contact_on_n)              # second: contact
    assert at(0.5 * (p.contact_on_n + p.contact_off_n))   # inside the band: stays
    assert not at(0.9 * p.contact_off_n)         # below off: released
    assert not at(0.5 * (p.contact_on_n + p.contact_off_n))
    assert est.switches == 2
    # with calibration, nothing is detected before arm_samples free samples were seen
    armed = GripForceEstimator(GripEstimatorParameters(arm_samples=3))
    for _ in range(5):
        assert not armed.update(theta, free + 5e-4 * per_newton, 0.1).contact
    assert not armed.armed


def _run_contact(e_ratio, dead_zone_pa, theta_c, stiffness=math.inf, noise_rad=0.005,
                 steps_pa=(500.0, 1000.0, 2000.0, 3000.0), hold_s=1.0):
    """Open-loop pressure: a 1.5 s ramp to just below touch, then a staircase above it."""
    actuator = TABLE1.replace(youngs_modulus_pa=0.96e6 * e_ratio, dead_zone_pa=dead_zone_pa)
    sim = PlantSimulator(PlantParameters(actuator=actuator, noise_std_rad=noise_rad, seed=2,
                                         grip_object=head_on_disc(theta_c, 1e-3, L, stiffness)))
    est = GripForceEstimator()
    touch = dead_zone_pa + free_effective_pressure_pa(theta_c, actuator)
    dt, ramp_s = 0.1, 1.5
    rows = []
    for k in range(int((ramp_s + hold_s * (len(steps_pa) + 1)) / dt)):
        t = k * dt
        if t < ramp_s:
            command = 0.98 * touch * t / ramp_s
        else:
            index = min(int((t - ramp_s) / hold_s), len(steps_pa))
            command = touch + (0.0, *steps_pa)[index]
        e = est.update(sim.measure_angle_rad(), sim.pressure_pa, dt)
        rows.append((t, sim.grip_force_n, e.force_n, e.contact))
        sim.set_command(command)
        sim.advance(dt)
    return np.array(rows), est


@pytest.mark.parametrize('theta_c', [1.0, 2.0, 3.0])
@pytest.mark.parametrize('e_ratio', [0.8, 1.0, 1.2])
@pytest.mark.parametrize('dead_zone_pa', [1000.0, 3000.0])
def test_estimate_within_ten_percent_with_e_and_dead_zone_errors(theta_c, e_ratio, dead_zone_pa):
    rows, est = _run_contact(e_ratio, dead_zone_pa, theta_c)
    assert est.scale == pytest.approx(e_ratio, rel=0.05)   # learned on the approach
    settled = rows[(rows[:, 0] > 1.5) & np.isclose((rows[:, 0] - 1.5) % 1.0, 0.9)]  # hold ends
    true, estimate = settled[:, 1], settled[:, 2]
    big = true >= 0.19e-3   # 10 % of the worst absolute error measured (docs/grip.md)
    assert big.sum() >= 2
    assert np.all(np.abs(estimate[big] - true[big]) <= 0.10 * true[big])
    assert np.all(np.abs(estimate - true) <= 0.02e-3)


@pytest.mark.parametrize('stiffness', [30.0, 300.0])
def test_soft_objects_too(stiffness):
    rows, _ = _run_contact(1.1, 2500.0, 2.0, stiffness)
    settled = rows[(rows[:, 0] > 1.5) & np.isclose((rows[:, 0] - 1.5) % 1.0, 0.9)]
    big = settled[:, 1] >= 0.19e-3
    assert big.sum() >= 2
    assert np.all(np.abs(settled[big, 2] - settled[big, 1]) <= 0.10 * settled[big, 1])


def test_a_long_blocked_hold_is_not_learnt_away():
    rows, est = _run_contact(1.0, 2000.0, 2.0, steps_pa=(2000.0,), hold_s=10.0)
    assert rows[-1, 1] > 0.2e-3
    assert rows[-1, 2] == pytest.approx(rows[-1, 1], rel=0.1)
    assert rows[-1, 3]   # still in contact


def test_contact_detected_within_three_samples_of_touch():
    rows, _ = _run_contact(1.0, 2000.0, 2.0)
    # touch: the true force first clearly above the threshold (1.5 x), open-loop steps
    touched = rows[rows[:, 1] >= 1.5 * GripEstimatorParameters().contact_on_n, 0][0]
    detected = rows[rows[:, 3] > 0, 0][0]
    assert 0.0 <= detected - touched <= 0.3 + 1e-9


@pytest.mark.parametrize('change, match', [
    (dict(contact_on_n=1e-5, contact_off_n=2e-5), 'contact_on_n'),
    (dict(lag_s=-1.0), 'lag_s'), (dict(on_samples=0), 'on_samples'),
    (dict(calibrate=1), 'calibrate'), (dict(actuator=None), 'actuator'),
    (dict(angle_noise_std_rad=math.nan), 'angle_noise_std_rad'),
])
def test_parameter_validation(change, match):
    with pytest.raises(ValueError, match=match):
        GripEstimatorParameters(**change)


def test_bad_samples_raise_and_leave_the_state():
    est = GripForceEstimator()
    est.update(0.5, 4000.0, 0.1)
    before = est.last
    for args in ((math.nan, 1.0, 0.1), (0.5, math.inf, 0.1), (0.5, 1.0, 0.0)):
        with pytest.raises(ValueError):
            est.update(*args)
    assert est.last == before
