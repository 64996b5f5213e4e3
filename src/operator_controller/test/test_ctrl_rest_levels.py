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

"""Running robustness estimates from rest levels: the node's counterpart of eq. (15)."""

import numpy as np
import pytest

from actuator_model import TABLE1, angle_from_pressure_saturated, pressure_from_angle
from operator_controller import ControllerParameters, make_controller
from operator_controller.rest_levels import (RestLevel, RestLevels, lipschitz_from_levels,
                                             robustness_values)
from operator_controller.robust import lipschitz_for_plant, lipschitz_from_signals

NOMINAL = TABLE1.replace(dead_zone_pa=2000.0)
LEVELS_RAD = (0.5, 1.0, 2.0, 3.0, 4.0, 2.5)
RATE_HZ, HOLD_S = 20.0, 3.0


def true_angle(e_factor):
    true_plant = NOMINAL.replace(youngs_modulus_pa=e_factor * NOMINAL.youngs_modulus_pa)
    return lambda p: angle_from_pressure_saturated(p, true_plant).value


def run(rest, plant, levels_rad=LEVELS_RAD, noise_rad=0.005, seed=1):
    """Hold the nominal inverse of each level; the angle moves for 0.6 s, then rests (noisy)."""
    rng = np.random.default_rng(seed)
    t, y_previous = 0.0, 0.0
    for level in levels_rad:
        u = float(pressure_from_angle(level, NOMINAL))
        y_rest = float(np.asarray(plant(u)))
        for k in range(int(HOLD_S * RATE_HZ)):
            moving = min(k / (0.6 * RATE_HZ), 1.0)
            y = y_previous + (y_rest - y_previous) * (1.0 - (1.0 - moving) ** 3)
            rest.add(t, level, u + rng.normal(0.0, 5.0), y + rng.normal(0.0, noise_rad))
            t += 1.0 / RATE_HZ
        y_previous = y_rest
    return rest


def test_rest_levels_are_the_static_map_at_rest_and_transients_are_left_out():
    plant = true_angle(1.2)
    levels = run(RestLevels(), plant).current()
    assert [round(level.angle_rad, 1) for level in levels] == \
        [round(plant(float(pressure_from_angle(r, NOMINAL))), 1) for r in LEVELS_RAD]
    for level, r in zip(levels, LEVELS_RAD):
        u = float(pressure_from_angle(r, NOMINAL))
        assert level.command_pa == pytest.approx(u, abs=5.0)
        assert level.angle_rad == pytest.approx(plant(u), abs=0.003)  # mean of the rest only
        # the samples after settle_s (one may fall either side of it: t is summed in floats)
        assert abs(level.samples - (HOLD_S - 1.5) * RATE_HZ) <= 1


def test_a_hold_that_does_not_rest_or_is_too_short_is_no_level():
    rest = RestLevels()
    for k in range(60):  # 3 s at 1 rad, but oscillating by +-0.1 rad: not at rest
        rest.add(k / RATE_HZ, 1.0, 5000.0, 1.0 + 0.1 * (-1) ** k)
    for k in range(60, 95):  # a new reference held 1.75 s: 0.25 s of rest < min_window_s
        rest.add(k / RATE_HZ, 2.0, 8000.0, 2.0)
    assert rest.current() == []
    for k in range(95, 200):
        rest.add(k / RATE_HZ, 2.0, 8000.0, 2.0)
    assert [level.angle_rad for level in rest.current()] == [2.0]
    rest.interrupt()  # safe state: the next sample starts a new hold
    rest.add(10.0, 2.0, 8100.0, 2.01)
    assert len(rest.current()) == 1


def test_a_level_close_to_an_old_one_replaces_it():
    rest = RestLevels(min_separation_pa=300.0, max_levels=3)
    for u in (4000.0, 6000.0, 4100.0, 8000.0, 10000.0):
        rest._insert(rest.levels, RestLevel(u, u / 1000.0, 10))
    assert [level.command_pa for level in rest.levels] == [4100.0, 8000.0, 10000.0]


def test_eq15_from_levels_is_lipschitz_from_signals_on_the_rest_points():
    ctrl = make_controller(ControllerParameters(mode='paper_loop', actuator=NOMINAL))
    ctrl.update(0.0, 3.0)  # K scheduled at 3 rad, as section 8
    rest = run(RestLevels(), true_angle(1.2))
    levels = rest.current()
    norm = robustness_values(rest, ctrl)['lipschitz_eq15']
    direct = lipschitz_from_signals([lv.command_pa for lv in levels],
                                    [lv.angle_rad for lv in levels], ctrl.operators).norm
    assert norm == direct
    model = lipschitz_for_plant(ctrl.operators, NOMINAL.replace(youngs_modulus_pa=1.152e6),
                                angle_range_rad=(0.4, 4.1))
    print(f'E x1.2: eq. (15) {norm:.3f} from levels, {model:.3f} model based')
    assert 0.5 * model < norm <= model + 0.02
    assert lipschitz_from_levels(levels[:1], ctrl.operators) is None


def test_the_pi_has_no_operator_to_estimate():
    ctrl = make_controller(ControllerParameters(mode='pi', actuator=NOMINAL))
    assert robustness_values(run(RestLevels(), true_angle(1.0)), ctrl) == \
        {'rest_levels': len(LEVELS_RAD)}
