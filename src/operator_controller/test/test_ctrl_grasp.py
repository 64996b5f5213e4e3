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

"""Grasp state machine and force regulator on a static contact model (pure, no simulator)."""

import math

import pytest

from actuator_model import angle_from_pressure_saturated
from actuator_model.grip import (free_effective_pressure_pa, pressure_moment_per_pa_m3,
                                 tip_motion_m_per_rad)
from operator_controller.controller import make_controller
from operator_controller.grasp import (APPROACH, GRIP, RELEASE, TRACK, GraspController,
                                       GraspParameters)
from operator_controller.grip_estimator import GripEstimatorParameters, GripForceEstimator
from operator_controller.parameters import ControllerParameters

NOMINAL = GripForceEstimator().params.actuator
G = pressure_moment_per_pa_m3(NOMINAL)
L = NOMINAL.length_m


class StaticContact:
    """Stand in for a quasi-static plant with a rigid object.

    The chamber holds the last command; the angle is eq. (10)'s, stopped at
    theta_c by a rigid object (if any); the force is the balance (G1) at theta_c.
    """

    def __init__(self, theta_c=2.0):
        self.theta_c = theta_c
        self.pressure = 0.0

    def angle(self):
        free = angle_from_pressure_saturated(self.pressure, NOMINAL).value
        return free if self.theta_c is None else min(free, self.theta_c)

    def force(self):
        if self.theta_c is None or self.angle() < self.theta_c:
            return 0.0
        p_free = NOMINAL.dead_zone_pa + free_effective_pressure_pa(self.theta_c, NOMINAL)
        return max(G * (self.pressure - p_free) / tip_motion_m_per_rad(self.theta_c, L), 0.0)


class RecordingController:
    """The angle controller's protocol around the shipped one, recording what it is asked."""

    def __init__(self):
        self.inner = make_controller(ControllerParameters())
        self.tracked = []

    def reset(self):
        self.inner.reset()

    def update(self, angle, reference, dt_s=None):
        return self.inner.update(angle, reference, dt_s)

    def track(self, command, angle, reference):
        self.tracked.append((command, angle, reference))
        self.inner.track(command, angle, reference)


def _run(grasp, plant, seconds, angle_ref=3.0, dt=0.1):
    commands = []
    for _ in range(int(round(seconds / dt))):
        u = grasp.update(plant.angle(), plant.pressure, angle_ref, dt)
        commands.append(u)
        plant.pressure = u
    return commands


def _grasp(params=GraspParameters(), **kwargs):
    events = []
    # the static plant has no bending lag: none to align the pressure with
    grasp = GraspController(RecordingController(),
                            GripForceEstimator(GripEstimatorParameters(lag_s=0.0)), params,
                            on_switch=events.append, **kwargs)
    return grasp, events


def test_approach_contact_regulate_release():
    grasp, events = _grasp()
    plant = StaticContact(2.0)
    grasp.set_force_ref(0.3e-3)
    grasp.grasp(True)
    _run(grasp, plant, 8.0)
    assert grasp.state == GRIP
    assert plant.force() == pytest.approx(0.3e-3, rel=0.02)
    assert grasp.estimator.last.force_n == pytest.approx(plant.force(), rel=0.02)
    grasp.set_force_ref(0.5e-3)
    _run(grasp, plant, 2.0)
    assert plant.force() == pytest.approx(0.5e-3, rel=0.02)
    grasp.grasp(False)
    commands = _run(grasp, plant, 1.0, angle_ref=0.0)
    assert commands[0] == 0.0 and plant.force() == 0.0
    assert grasp.state == TRACK
    assert [e.to_state for e in events] == [APPROACH, GRIP, RELEASE, TRACK]
    assert events == grasp.events and all(e.reason for e in events)
    assert 'contact at 2' in events[1].reason and 'release asked' in events[2].reason
    # bumpless hand-back from the vented chamber
    assert grasp.angle_controller.tracked[-1][0] == 0.0


def test_no_contact_behaves_as_angle_tracking():
    grasp, events = _grasp()
    plant = StaticContact(None)
    grasp.set_force_ref(0.3e-3)
    grasp.grasp(True)
    _run(grasp, plant, 12.0, angle_ref=2.5)
    assert grasp.state == APPROACH and [e.to_state for e in events] == [APPROACH]
    assert plant.angle() == pytest.approx(2.5, abs=0.02)
    assert abs(grasp.estimator.last.force_n) < 1e-5


@pytest.mark.parametrize('force_ref_n', [0.4e-3, 5e-3])
def test_no_command_exceeds_the_force_limit_or_the_pressure_limit(force_ref_n):
    params = GraspParameters(force_limit_n=0.35e-3, max_pressure_pa=14e3)
    grasp, _ = _grasp(params)
    plant = StaticContact(2.0)
    grasp.set_force_ref(force_ref_n)
    grasp.grasp(True)
    commands = _run(grasp, plant, 10.0, angle_ref=5.0)
    assert max(commands) <= 14e3
    assert plant.force() <= 0.35e-3 * 1.01
    assert grasp.force_command_n == 0.35e-3
    # the cap holds at every sample, in every state, by the calibrated model
    assert all(u >= 0.0 for u in commands)


def test_object_removed_mid_grip_releases_without_runaway():
    grasp, events = _grasp()
    plant = StaticContact(2.0)
    grasp.set_force_ref(0.5e-3)
    grasp.grasp(True)
    _run(grasp, plant, 8.0)
    assert grasp.state == GRIP
    plant.theta_c = None        # the object is taken away: the body bends on
    commands = _run(grasp, plant, 5.0)  # the default loop settles 3 rad within about 2.5 s
    assert 'contact lost' in [e for e in events if e.to_state == RELEASE][0].reason
    assert commands[0] == 0.0   # vented at once
    # then plain angle tracking of the 3 rad reference: no runaway to the clamp
    assert grasp.state == TRACK
    assert max(commands) < NOMINAL.dead_zone_pa + free_effective_pressure_pa(3.0, NOMINAL) + 1e3
    assert plant.angle() == pytest.approx(3.0, abs=0.05)


def test_slip_past_the_contact_releases():
    grasp, events = _grasp(GraspParameters(slip_angle_rad=0.2))
    plant = StaticContact(2.0)
    grasp.set_force_ref(0.6e-3)
    grasp.grasp(True)
    _run(grasp, plant, 8.0)
    plant.theta_c = 2.3         # the object gives way (soft, crushed) but still pushes back
    _run(grasp, plant, 1.0)
    assert any('past the contact' in e.reason for e in events)


def test_cancel_during_the_approach():
    grasp, events = _grasp()
    plant = StaticContact(None)
    grasp.grasp(True)
    _run(grasp, plant, 1.0)
    grasp.grasp(False)
    commands = _run(grasp, plant, 0.5)
    assert 'cancelled' in events[1].reason and commands[0] == 0.0


def test_values_and_validation():
    grasp, _ = _grasp()
    values = grasp.values()
    assert values['grasp_state'] == TRACK and values['force_limit_n'] == 1e-3
    with pytest.raises(ValueError, match='force reference'):
        grasp.set_force_ref(-1.0)
    with pytest.raises(ValueError, match='force reference'):
        grasp.set_force_ref(math.nan)
    with pytest.raises(ValueError, match='safety cap'):
        GraspParameters(max_pressure_pa=70e3)
    with pytest.raises(ValueError, match='force_limit_n'):
        GraspParameters(force_limit_n=0.0)
    with pytest.raises(ValueError, match='angle reference'):
        grasp.update(0.1, 1000.0, math.inf, 0.1)


def test_unsure_pairs_neither_calibrate_nor_make_the_contact():
    """certain=False (FramePairing not sure the pressure is the angle's frame's).

    The same approach with every pair unsure: no calibration sample, and no contact
    even when pressed on the object (held at the force limit, as in every state); with
    sure pairs the same approach calibrates and grips.
    """
    grasp, _ = _grasp()
    plant = StaticContact(2.0)
    grasp.set_force_ref(0.3e-3)
    grasp.grasp(True)
    for _ in range(80):
        plant.pressure = grasp.update(plant.angle(), plant.pressure, 3.0, 0.1, certain=False)
    assert grasp.estimator.calibration_samples == 0
    assert grasp.state == APPROACH and plant.force() > 0.0   # pressed, no contact seen
    # ... and never harder than the force limit, which bounds every state's command
    assert plant.force() <= 1.02 * grasp.params.force_limit_n
    sure, _ = _grasp()
    sure.set_force_ref(0.3e-3)
    sure.grasp(True)
    _run(sure, StaticContact(2.0), 8.0)
    assert sure.estimator.calibration_samples > 0 and sure.state == GRIP
