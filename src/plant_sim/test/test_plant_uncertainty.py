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

"""The declared uncertainty set: fixed-seed draws, disjoint tuning / held-out sets, ranges."""

import math

import numpy as np
import pytest

from plant_sim import uncertainty as u
from plant_sim.closed_loop import run_closed_loop
from plant_sim.dynamics import PlantSimulator
from plant_sim.staircase import clip_levels, counted_steps, staircase, step_table


def test_tuning_and_held_out_seeds_are_disjoint():
    assert not set(u.TUNING_SEEDS) & set(u.HELD_OUT_SEEDS)
    tuning = {c.seed for c in u.tuning_set(u.TUNING_SIZE)}
    held = {c.seed for c in u.held_out_set(u.HELD_OUT_SIZE)}
    assert not tuning & held
    assert len(held) == u.HELD_OUT_SIZE >= 20


def test_draws_are_deterministic_and_inside_the_set():
    first, again = u.held_out_set(8), u.held_out_set(8)
    assert first == again
    assert all(u.in_set(c) for c in u.tuning_set(50) + u.held_out_set(50))
    assert u.draw_plant(1234) != u.draw_plant(1235)


def test_draws_cover_the_ranges():
    cases = [u.draw_plant(s) for s in range(3000, 3400)]
    e = [c.e_factor for c in cases]
    assert min(e) < 0.65 and max(e) > 1.35
    assert {c.late_samples for c in cases} == {1, 2, 3}
    assert min(c.dead_zone_pa for c in cases) < 200 and max(c.dead_zone_pa for c in cases) > 3800


def test_nominal_is_the_rig_and_in_the_set():
    case = u.nominal()
    # The rig is judged on its own (no extra sample late); one extra sample puts it in the set.
    assert case.late_samples == 0 and case.loop_late_samples == 1 and not u.in_set(case)
    assert u.in_set(case.replace(late_samples=1))
    params = case.plant_parameters()
    assert params.actuator.dead_zone_pa == 2000.0 and params.noise_std_rad == u.NOISE_STD_RAD


@pytest.mark.parametrize('change', [{'late_samples': -1}, {'e_factor': -1.0},
                                    {'jitter_s': math.nan}, {'late_samples': 1.5}])
def test_bad_cases_raise(change):
    with pytest.raises(ValueError):
        u.PlantCase(**change)


class _Echo:
    """Controller stub: holds 10 kPa and records the angles it is given."""

    def __init__(self):
        self.seen = []

    def reset(self):
        self.seen = []

    def update(self, angle_rad, reference_rad):
        self.seen.append(angle_rad)
        return 10e3


@pytest.mark.parametrize('late', [1, 2, 3])
def test_late_samples_hand_over_older_measurements(late):
    plant = PlantSimulator(u.nominal().replace(noise_std_rad=0.0).plant_parameters())
    controller = _Echo()
    result = run_closed_loop(plant, controller, 1.0, 2.0, 0.1, late_samples=late)
    seen = np.asarray(controller.seen)
    truth = result.angle_true_rad
    np.testing.assert_allclose(seen[late - 1:], truth[:truth.size - late + 1], atol=1e-12)
    np.testing.assert_allclose(result.angle_measured_rad, seen)


def test_jitter_delays_commands_within_its_bound():
    base = u.nominal().replace(noise_std_rad=0.0).plant_parameters()

    def pressure(jitter):
        plant = PlantSimulator(base)
        return run_closed_loop(plant, _Echo(), 1.0, 1.0, 0.1, jitter_s=jitter,
                               jitter_seed=3).pressure_pa
    calm, jittery = pressure(0.0), pressure(0.015)
    assert np.all(jittery <= calm + 1e-9)        # later commands: the chamber lags behind
    assert np.any(jittery < calm - 1.0)
    with pytest.raises(ValueError):
        run_closed_loop(PlantSimulator(base), _Echo(), 1.0, 1.0, 0.1, late_samples=0)


def test_clip_levels_keeps_steps_within_reach():
    schedule = staircase(4.4, 2.0)
    clipped = clip_levels(schedule, 3.5)
    assert clipped.levels_rad == (0.5, 1.0, 2.0, 3.0, 3.5, 3.5, 2.5, 0.5)
    t = np.arange(0.0, schedule.end_s, 0.1)
    table = step_table(t, clipped.reference_rad(t), clipped)
    # 3.5 -> 3.5 is no step and is not counted; the rest are.
    assert [(r.from_rad, r.to_rad) for r in counted_steps(table)] == [
        (0.0, 0.5), (0.5, 1.0), (1.0, 2.0), (2.0, 3.0), (3.0, 3.5), (3.5, 2.5), (2.5, 0.5)]
    with pytest.raises(ValueError):
        clip_levels(schedule, 0.0)
