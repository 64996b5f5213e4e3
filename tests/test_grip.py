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

"""Grip force across packages: the plant's object against the estimator and the camera.

Workspace test: the controller package does not depend on the simulator, so the
runs of operator_controller.grip_estimator against plant_sim live here.
"""

import math

import numpy as np
import pytest

from actuator_model import TABLE1
from actuator_model.grip import DiscObject, free_effective_pressure_pa, head_on_disc
from operator_controller.grip_estimator import GripEstimatorParameters, GripForceEstimator
from plant_sim.dynamics import PlantParameters, PlantSimulator

L = TABLE1.length_m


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
    big = true >= 0.09e-3   # 10 x the worst absolute error measured: 8.2 uN (docs/grip.md)
    assert big.sum() >= 3
    assert np.all(np.abs(estimate[big] - true[big]) <= 0.10 * true[big])
    assert np.all(np.abs(estimate - true) <= 0.01e-3)


@pytest.mark.parametrize('stiffness', [30.0, 300.0])
def test_soft_objects_too(stiffness):
    rows, _ = _run_contact(1.1, 2500.0, 2.0, stiffness)
    settled = rows[(rows[:, 0] > 1.5) & np.isclose((rows[:, 0] - 1.5) % 1.0, 0.9)]
    big = settled[:, 1] >= 0.09e-3
    assert big.sum() >= 3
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


def test_the_object_is_drawn_and_does_not_move_the_angle_estimate():
    from angle_estimator.estimator import AngleEstimator
    from plant_sim.camera import CameraParameters, CameraRenderer, object_disc_px
    camera = CameraParameters(noise_std=3.0, blur_sigma_px=1.0)
    for theta, obj in ((2.0, head_on_disc(2.0, 1e-3, L)),
                       (1.2, DiscObject(0.5 * L, 0.3 * L, 0.6e-3)),   # near the body
                       (3.0, head_on_disc(3.0, 0.5e-3, L))):
        plain = CameraRenderer(camera, L).render(theta).image
        with_object = CameraRenderer(camera, L, obj).render(theta).image
        (cx, cy), _ = object_disc_px(obj, camera)
        pixel = with_object[int(round(cy)), int(round(cx))]
        assert np.abs(pixel.astype(int) - camera.object_rgb).max() < 15   # drawn at its place
        assert not np.array_equal(plain, with_object)
        estimates = [AngleEstimator().estimate(image).angle_rad for image in (plain, with_object)]
        # a touching object changes only the blurred rim of the tip marker (measured <= 2 mrad)
        assert estimates[1] == pytest.approx(estimates[0], abs=5e-3)
        assert estimates[1] == pytest.approx(theta, abs=0.03)
