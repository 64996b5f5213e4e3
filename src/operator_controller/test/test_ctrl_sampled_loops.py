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

"""The paper loop (Fig. 6 sampled literally) and the baseline PI.

Tracker, clamp, anti-windup, tracking.
"""

import math

import numpy as np
import pytest

from actuator_model import TABLE1, critical_pressure_pa, pressure_from_angle
from operator_controller import (BaselinePI, ControllerParameters, PaperLoopController, PITracker,
                                 deadbeat_k_m2_per_pa, make_controller)

DEAD = TABLE1.replace(dead_zone_pa=2000.0)
OP = ControllerParameters(mode='paper_loop', actuator=DEAD)
PI = ControllerParameters(mode='pi', actuator=DEAD)


def test_pi_tracker_backward_euler():
    pi = PITracker(kp=2.0, ki_per_s=5.0, period_s=0.1)
    assert pi.step(1.0) == pytest.approx(2.0 + 0.5)
    assert pi.step(1.0) == pytest.approx(2.0 + 1.0)
    assert pi.step(0.0, freeze=True) == pytest.approx(1.0)
    assert pi.step(1.0, fraction=0.5) == pytest.approx(2.0 + 1.25)
    pi.track(10.0, 1.0)
    assert pi.output(1.0, freeze=True) == pytest.approx(10.0)
    with pytest.raises(ValueError, match='period_s'):
        PITracker(1.0, 1.0, 0.0)


def test_default_clamp_is_below_critical_pressure_with_margin():
    p_crit = critical_pressure_pa(DEAD)
    assert OP.max_pressure_pa == pytest.approx(2000.0 + 0.95 * p_crit)
    assert OP.max_pressure_pa < 60e3 and OP.p_min_pa == 0.0
    # A limit above the model's only leaves the model's clamp; none is above 60 kPa.
    assert OP.replace(p_max_pa=2000.0 + 1.01 * p_crit).max_pressure_pa == OP.max_pressure_pa
    assert OP.replace(p_max_pa=12000.0).max_pressure_pa == 12000.0
    with pytest.raises(ValueError, match='p_max_pa must be a number in'):
        OP.replace(p_max_pa=60001.0)
    with pytest.raises(ValueError, match='must be > p_min'):
        OP.replace(p_min_pa=5000.0, p_max_pa=4000.0)


@pytest.mark.parametrize('field, value, match', [
    ('mode', 'pid', 'mode must be one of'), ('K', math.nan, 'K must be a finite number'),
    ('k_ratio', -1.0, 'k_ratio'), ('kp', -1.0, 'kp must be >= 0'),
    ('sample_period_s', 0.0, 'sample_period_s'), ('ki', math.nan, 'finite'),
    ('pressure_margin', 1.0, 'pressure_margin')])
def test_bad_parameters_raise_with_the_name(field, value, match):
    with pytest.raises(ValueError, match=match):
        OP.replace(**{field: value})


@pytest.mark.parametrize('params', [OP, PI])
def test_command_is_clamped_and_integrator_does_not_wind_up(params):
    ctrl = make_controller(params)
    # The actuator is stuck at 0 rad while the reference asks for 4 rad: saturation.
    commands = [ctrl.update(0.0, 4.0) for _ in range(50)]
    assert max(commands) == pytest.approx(params.max_pressure_pa)
    assert min(commands) >= params.p_min_pa
    integral_at_limit = ctrl.tracker.integral
    for _ in range(50):
        ctrl.update(0.0, 4.0)
    assert ctrl.tracker.integral == pytest.approx(integral_at_limit, rel=1e-12)
    assert ctrl.saturated
    # Leaving saturation: once the angle passes the reference the command leaves
    # the limit within two samples (a wound-up integral would hold it there).
    ctrl.update(4.05, 4.0)
    assert ctrl.update(4.05, 4.0) < params.max_pressure_pa
    assert not ctrl.saturated


def test_pi_leaves_saturation_at_once():
    ctrl = BaselinePI(PI)
    for _ in range(100):
        ctrl.update(0.0, 4.0)
    assert ctrl.update(4.05, 4.0) < PI.max_pressure_pa


def test_without_anti_windup_the_integral_would_grow():
    """The same situation with limits far away integrates freely (the test above can fail)."""
    ctrl = BaselinePI(PI.replace(p_max_pa=None, pressure_margin=0.0))
    tracker = ctrl.tracker
    before = tracker.integral
    ctrl.update(0.0, 0.001)  # tiny error, no saturation: it integrates
    assert tracker.integral > before


def test_operator_command_equals_operator_composition():
    ctrl = PaperLoopController(OP)
    ctrl.update(1.0, 3.0)  # schedules K for r = 3 rad
    for v, y in [(3.0, 1.0), (2.0, 2.5), (3.1, 0.0), (0.5, 0.2)]:
        fast = ctrl._command(v, y, 3.0)
        assert fast == pytest.approx(ctrl.command_from_operators(v, y), rel=1e-10)


def test_operator_at_equilibrium_commands_the_model_pressure():
    """With y = r = v: u = B^-1(N^-1(r) - A(r)) = p(r), the model inverse (eq. 10)."""
    ctrl = PaperLoopController(OP)
    for r in (0.5, 1.0, 3.0, 4.0):
        ctrl.update(r, r)
        assert ctrl.command_from_operators(r, r) == pytest.approx(
            float(pressure_from_angle(r, DEAD)), rel=1e-9)


def test_scheduled_k_follows_the_reference():
    ctrl = PaperLoopController(OP)
    ctrl.update(0.0, 3.0)
    assert ctrl.k_m2_per_pa == pytest.approx(0.6 * deadbeat_k_m2_per_pa(DEAD, 3.0))
    ctrl.update(0.0, 1.0)
    assert ctrl.k_m2_per_pa == pytest.approx(0.6 * deadbeat_k_m2_per_pa(DEAD, 1.0))
    fixed = PaperLoopController(OP.replace(K=-1e-9))
    fixed.update(0.0, 1.0)
    assert fixed.k_m2_per_pa == -1e-9


@pytest.mark.parametrize('params', [OP, PI])
def test_track_gives_a_bumpless_start(params):
    ctrl = make_controller(params)
    for _ in range(20):
        ctrl.update(1.0, 3.0)  # winds the integral up towards the limit
    ctrl.track(0.0, 0.0, 3.0)
    first = ctrl.update(0.0, 3.0)
    # Only one integrator increment away from the tracked 0 Pa, not the old command.
    du_dv = 1.0 if params.mode == 'pi' else 2.0 * ctrl.operators.c1_m2 / abs(ctrl.k_m2_per_pa)
    step = abs(ctrl.tracker.increment(3.0)) * du_dv
    assert 0.0 <= first <= step + 1e-6


@pytest.mark.parametrize('params', [OP, PI])
def test_bad_input_raises_value_error(params):
    ctrl = make_controller(params)
    with pytest.raises(ValueError, match='angle must be finite'):
        ctrl.update(math.nan, 1.0)
    with pytest.raises(ValueError, match='above the reachable maximum'):
        ctrl.update(0.0, params.max_reference_rad + 1e-6)
    with pytest.raises(ValueError, match='>= 0'):
        ctrl.update(0.0, -0.1)


def test_reset_clears_state():
    ctrl = PaperLoopController(OP)
    first = ctrl.update(0.5, 3.0)
    for _ in range(5):
        ctrl.update(0.5, 3.0)
    ctrl.reset()
    assert ctrl.update(0.5, 3.0) == pytest.approx(first)
    assert np.isfinite(first)


@pytest.mark.parametrize('params', [OP, PI])
def test_sample_period_schedules_the_integrator_step(params):
    ctrl = make_controller(params)
    assert ctrl.set_sample_period(0.02) is True
    assert ctrl.tracker.increment(1.0) == pytest.approx(ctrl.tracker.ki_per_s * 0.02)
    low, high = params.valid_period_range_s
    assert ctrl.set_sample_period(high * 2.0) is False
    assert ctrl.period_s == high * 2.0  # still used: it is the measured period
    with pytest.raises(ValueError, match='period_s'):
        ctrl.set_sample_period(0.0)
