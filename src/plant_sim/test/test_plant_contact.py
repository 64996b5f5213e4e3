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

"""The plant with an object in the body's way: rigid constraint, soft penalty, release."""

import math

import numpy as np
import pytest

from actuator_model import TABLE1
from actuator_model.grip import (DiscObject, contact_geometry, free_effective_pressure_pa,
                                 head_on_disc, pressure_for_tip_force_pa,
                                 pressure_moment_per_pa_m3)
from plant_sim.dynamics import PlantParameters, PlantSimulator

L = TABLE1.length_m
G = pressure_moment_per_pa_m3(TABLE1)


def _settled(obj, pressure_pa, static_model='bellows', duration_s=2.0, actuator=TABLE1):
    sim = PlantSimulator(PlantParameters(grip_object=obj, static_model=static_model,
                                         actuator=actuator))
    sim.set_command(pressure_pa)
    sim.advance(duration_s)
    return sim


@pytest.mark.parametrize('static_model', ['bellows', 'exact'])
@pytest.mark.parametrize('theta_c', [0.6, 2.0, 3.5])
def test_rigid_object_stops_the_body_at_the_contact_angle(static_model, theta_c):
    obj = head_on_disc(theta_c, 1e-3, L)
    p = 1000.0 + free_effective_pressure_pa(theta_c, TABLE1, 'bellows' if static_model ==
                                             'bellows' else 'exact') * 1.0
    sim = _settled(obj, p + 2000.0, static_model)
    assert sim.contact_angle_rad == pytest.approx(theta_c, abs=1e-9)
    assert sim.angle_rad == pytest.approx(theta_c, abs=1e-12)
    # the constraint force is the balance (G1) at the contact angle: 3 kPa above the free curve
    law = 'bellows' if static_model == 'bellows' else 'exact'
    h = contact_geometry(theta_c, L, obj).lever_arm_m
    expected = G * (sim.pressure_pa - free_effective_pressure_pa(theta_c, TABLE1, law)) / h
    assert sim.grip_force_n == pytest.approx(expected, rel=1e-6)
    assert sim.in_contact


def test_rigid_object_lets_go_when_the_pressure_falls():
    obj = head_on_disc(2.0, 1e-3, L)
    sim = _settled(obj, pressure_for_tip_force_pa(5e-4, 2.0, TABLE1))
    assert sim.grip_force_n == pytest.approx(5e-4, rel=1e-6)
    sim.set_command(free_effective_pressure_pa(1.0, TABLE1))
    sim.advance(2.0)
    assert sim.angle_rad == pytest.approx(1.0, abs=1e-3)
    assert sim.grip_force_n == 0.0 and not sim.in_contact


def test_the_force_rises_with_the_pressure_and_the_angle_does_not():
    obj = head_on_disc(1.5, 1e-3, L)
    forces = []
    for extra_pa in (500.0, 1500.0, 3000.0):
        sim = _settled(obj, free_effective_pressure_pa(1.5, TABLE1) + extra_pa)
        assert sim.angle_rad == pytest.approx(1.5, abs=1e-12)
        forces.append(sim.grip_force_n)
    assert forces == pytest.approx([G * e / contact_geometry(1.5, L, obj).lever_arm_m
                                    for e in (500.0, 1500.0, 3000.0)], rel=1e-6)


@pytest.mark.parametrize('stiffness', [3.0, 30.0, 1e3, 1e6])
def test_soft_object_force_is_stiffness_times_penetration_and_balances(stiffness):
    obj = head_on_disc(2.0, 1e-3, L, stiffness)
    sim = _settled(obj, pressure_for_tip_force_pa(4e-4, 2.0, TABLE1), duration_s=3.0)
    geometry = contact_geometry(sim.angle_rad, L, obj)
    assert geometry.gap_m < 0.0 and sim.angle_rad > 2.0
    assert sim.grip_force_n == pytest.approx(-stiffness * geometry.gap_m, rel=1e-9)
    # at rest: G (p_eff - p_free(theta)) = F h (G1) with the contact's own lever arm
    moment = G * (sim.pressure_pa - free_effective_pressure_pa(sim.angle_rad, TABLE1))
    assert moment == pytest.approx(sim.grip_force_n * geometry.lever_arm_m, rel=1e-4)
    assert abs(sim.angular_velocity_rad_s) < 1e-6


def test_stiff_soft_object_does_not_ring():
    obj = head_on_disc(2.0, 1e-3, L, 1e6)
    sim = PlantSimulator(PlantParameters(grip_object=obj))
    sim.set_command(pressure_for_tip_force_pa(4e-4, 2.0, TABLE1))
    forces = []
    for _ in range(300):
        sim.advance(0.005)
        forces.append(sim.grip_force_n)
    forces = np.array(forces)
    assert np.all(np.isfinite(forces))
    assert forces.max() < 4e-4 * 1.2  # the regulator's lag, no numerical ringing
    assert forces[-1] == pytest.approx(4e-4, rel=1e-3)


def test_an_object_out_of_reach_changes_nothing():
    far = DiscObject(-5e-3, -5e-3, 1e-3)  # behind the base, on the other side
    free, blocked = PlantSimulator(PlantParameters()), PlantSimulator(
        PlantParameters(grip_object=far))
    assert blocked.contact_angle_rad is None
    for sim in (free, blocked):
        sim.set_command(9000.0)
        sim.advance(0.5)
        sim.set_command(3000.0)
        sim.advance(0.5)
    assert blocked.angle_rad == pytest.approx(free.angle_rad, rel=1e-12)
    assert blocked.angular_velocity_rad_s == pytest.approx(free.angular_velocity_rad_s,
                                                           rel=1e-9)
    assert blocked.pressure_pa == free.pressure_pa and blocked.grip_force_n == 0.0


def test_object_placed_into_the_bent_body_pushes_it_back_and_retune_keeps_the_grip():
    sim = PlantSimulator(PlantParameters())
    sim.set_command(free_effective_pressure_pa(3.0, TABLE1))
    sim.advance(1.5)
    obj = head_on_disc(2.0, 1e-3, L)
    sim.retune(sim.params.replace(grip_object=obj))
    sim.advance(0.01)
    assert sim.angle_rad == pytest.approx(2.0, abs=1e-12) and sim.grip_force_n > 0
    force = sim.grip_force_n
    sim.retune(sim.params.replace(damping_ratio=0.8))  # same object: still held
    sim.advance(0.001)
    assert sim.angle_rad == 2.0 and sim.grip_force_n == pytest.approx(force, rel=1e-9)
    sim.retune(sim.params.replace(grip_object=None))  # removed: the body bends on
    sim.advance(1.0)
    assert sim.angle_rad == pytest.approx(3.0, abs=1e-2) and sim.grip_force_n == 0.0


def test_reset_clears_the_contact():
    obj = head_on_disc(1.0, 1e-3, L)
    sim = _settled(obj, 8000.0)
    assert sim.in_contact
    sim.reset()
    assert not sim.in_contact and sim.angle_rad == 0.0


def test_object_validation():
    with pytest.raises(ValueError, match='overlaps the straight actuator'):
        PlantParameters(grip_object=DiscObject(0.5 * L, 0.0, 1e-3))
    with pytest.raises(ValueError, match='DiscObject'):
        PlantParameters(grip_object=(1.0, 2.0, 3.0))
    assert math.isinf(PlantParameters(grip_object=head_on_disc(1.0, 1e-3, L)).grip_object
                      .stiffness_n_per_m)

