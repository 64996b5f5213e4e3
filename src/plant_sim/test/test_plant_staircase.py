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

"""Staircase schedule and per-step metrics on constructed signals (plant_sim.staircase)."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from plant_sim.staircase import (STAIRCASE_LEVELS_RAD, Schedule, floor_level_rad,
                                 format_step_table, staircase, step_band_rad, step_table,
                                 worst_step)


def test_schedule_levels_times_and_reference():
    sched = staircase(4.4397, dwell_s=2.0)
    assert sched.levels_rad == (0.5, 1.0, 2.0, 3.0, 4.0, 4.4397, 2.5, 0.5)
    assert len(STAIRCASE_LEVELS_RAD) == 8 and sched.end_s == 16.0
    assert sched.reference_rad(-0.1) == 0.0 and sched(0.0) == 0.5 and sched(1.999) == 0.5
    assert_allclose(sched.reference_rad(np.array([2.0, 9.5, 15.9])), [1.0, 4.0, 0.5])
    assert sched.steps()[5] == (10.0, 12.0, 4.0, 4.4397)
    with pytest.raises(ValueError, match='increase strictly'):
        Schedule((0.0, 0.0), (1.0, 2.0))
    with pytest.raises(ValueError, match='dwell_s'):
        staircase(4.0, dwell_s=0.0)
    assert floor_level_rad(4.43966) == pytest.approx(4.43)
    assert floor_level_rad(4.43) == pytest.approx(4.43)


def _exponential_steps(sched, tau, t):
    """Each step approaches its level as 1 - exp(-(t - t_i) / tau) from the previous level."""
    y = np.zeros_like(t)
    for start, end, low, high in sched.steps():
        inside = (t >= start) & (t < end)
        y[inside] = high + (low - high) * np.exp(-(t[inside] - start) / tau)
    return y


def test_settling_is_interpolated_with_the_band_of_each_step():
    sched = Schedule((0.0, 3.0, 6.0), (0.5, 3.0, 2.9))
    tau = 0.2
    t = np.arange(0.0, 9.0, 0.001)
    rows = step_table(t, _exponential_steps(sched, tau, t), sched)
    # Band: max(2 % of the step, 0.02 rad): 0.02 for 0.5 and 0.1 rad steps, 0.05 for 2.5 rad.
    assert [r.band_rad for r in rows] == [0.02, pytest.approx(0.05), 0.02]
    for r in rows:
        size = abs(r.to_rad - r.from_rad)
        assert r.settling_time_s == pytest.approx(tau * math.log(size / r.band_rad), abs=2e-3)
        assert r.overshoot_fraction == 0.0
        assert r.steady_state_error_rad < 1e-5  # 2.5 exp(-2.7 / 0.2) at most
    assert step_band_rad(1.0, 0.0) == 0.02


def test_overshoot_and_peak_pressure_of_a_downward_step():
    sched = Schedule((0.0, 1.0), (3.0, 1.0), initial_rad=3.0)
    t = np.arange(0.0, 4.0, 0.01)
    y = np.where(t < 1.0, 3.0, 1.0 - 0.1 * np.exp(-(t - 1.0) / 0.3) * np.sin(5 * (t - 1.0)))
    p = 1000.0 * y
    rows = step_table(t, y, sched, p)
    low = np.min(y[t >= 1.0])
    assert rows[1].overshoot_fraction == pytest.approx((1.0 - low) / 2.0, rel=1e-9)
    assert rows[1].peak_pressure_pa == pytest.approx(np.max(p[t >= 1.0]))
    assert math.isnan(rows[0].settling_time_s)  # 3 -> 3: no step


def test_never_settled_unreachable_and_worst():
    sched = Schedule((0.0, 2.0), (1.0, 5.0))
    t = np.arange(0.0, 4.0, 0.01)
    y = np.where(t < 2.0, 1.0 - np.exp(-t / 0.1), 3.0)
    rows = step_table(t, y, sched, max_reachable_rad=4.0)
    assert math.isinf(rows[1].settling_time_s) and not rows[1].reachable
    settle, over, sse = worst_step(rows)
    assert settle == pytest.approx(rows[0].settling_time_s) and over == 0.0
    table = format_step_table({'case': rows})
    assert '0 -> 1' in table and '(unreachable)' in table and 'never' in table
    with pytest.raises(ValueError, match='equal lengths'):
        step_table(t, y[:-1], sched)
