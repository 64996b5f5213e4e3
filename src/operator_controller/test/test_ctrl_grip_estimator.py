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

"""Grip force estimator (pure): free noise floor, contact hysteresis, validation.

The runs against the simulated plant (calibration, the 10 % target) are in
tests/test_grip.py: this package does not depend on the simulator.
"""

import math

import numpy as np
import pytest

from actuator_model import TABLE1
from actuator_model.grip import free_effective_pressure_pa
from operator_controller.grip_estimator import GripEstimatorParameters, GripForceEstimator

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
    assert est.params.contact_on_n > 5 * floors.max()   # 5 sigma: no false contact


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


def test_frame_pairing_waits_for_a_late_pressure():
    from operator_controller.grip_estimator import FramePairing
    pairing = FramePairing()
    assert pairing.angle(0.0, 0.1, 0.1) is None            # no pressure yet
    assert pairing.pressure(0.0, 1000.0) == (0.1, 1000.0)  # the waiting angle gets it
    assert pairing.pressure(0.100, 1100.0) is None
    assert pairing.angle(0.105, 0.2, 0.1) == (0.2, 1100.0)  # normal: pressure first
    # loaded: the angle of the frame at 0.2 s comes before that frame's pressure
    assert pairing.angle(0.205, 0.3, 0.1) is None
    assert pairing.pressure(0.215, 1200.0) == (0.3, 1200.0)
    assert pairing.deferred == 2
    # a pressure that never comes: after half a period the newest one is used
    assert pairing.angle(0.320, 0.4, 0.1) is None
    assert pairing.expire(0.350, 0.1) is None
    assert pairing.expire(0.380, 0.1) == (0.4, 1200.0)
    assert pairing.expire(0.500, 0.1) is None
    # no pressure at all yet: an angle that waited too long is dropped, never paired with None
    fresh = FramePairing()
    assert fresh.angle(0.0, 0.1, 0.1) is None and fresh.expire(1.0, 0.1) is None


def test_frame_pairing_is_certain_only_of_regular_angles_paired_fresh():
    from operator_controller.grip_estimator import FramePairing
    pairing, period = FramePairing(), 0.1
    verdicts = []
    for k, angle_s in enumerate((0.005, 0.105, 0.205, 0.305)):   # pressure first, regular
        assert pairing.pressure(angle_s - 0.004, 1000.0 + k) is None
        assert pairing.angle(angle_s, 0.1 * k, period) == (0.1 * k, 1000.0 + k)
        verdicts.append(pairing.certain)
    assert verdicts == [False, True, True, True]   # the first has no interval to judge
    # a starved process: the next angle 0.27 s late, then one in a burst right after it
    pairing.pressure(0.570, 2000.0)
    assert pairing.angle(0.575, 0.5, period) == (0.5, 2000.0) and not pairing.certain
    assert pairing.angle(0.585, 0.6, period) == (0.6, 2000.0) and not pairing.certain
    # regular again: the angle waits for its pressure and keeps its verdict
    assert pairing.angle(0.685, 0.7, period) is None
    assert pairing.pressure(0.690, 2100.0) == (0.7, 2100.0) and pairing.certain
    # paired by expiry with whatever pressure is newest: never certain
    assert pairing.angle(0.785, 0.8, period) is None
    assert pairing.expire(0.840, period) == (0.8, 2100.0) and not pairing.certain
    assert pairing.uncertain == 4


def test_an_unsure_sample_neither_switches_a_contact_on_nor_calibrates():
    p = GripEstimatorParameters(calibrate=False)
    est = GripForceEstimator(p)
    theta = 1.0
    free = NOMINAL.dead_zone_pa + free_effective_pressure_pa(theta, NOMINAL)
    per_newton = 1.0 / est.update(theta, free + 1.0, 0.1).force_n  # Pa per N
    est.reset()
    above = free + 2.0 * p.contact_on_n * per_newton
    for _ in range(3):
        assert not est.update(theta, above, 10.0, switch_on=False).contact
    assert est.update(theta, above, 10.0).contact          # a sure sample switches it on
    assert not est.update(theta, free, 10.0, switch_on=False).contact   # off: any sample
    # learn=False: no calibration sample, on the approach's ramp as anywhere
    learning = GripForceEstimator()
    for k, theta in enumerate(np.linspace(0.5, 1.5, 20)):
        pressure = NOMINAL.dead_zone_pa + free_effective_pressure_pa(theta, NOMINAL)
        learning.update(theta, pressure, 0.1, learn=k % 2 == 0)
    assert 0 < learning.calibration_samples <= 10
