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

"""Headless grasp scenario: the acceptance figures on a few objects, and the safety cases."""

import math

import numpy as np
import pytest

from actuator_bringup.grasp_headless import (CASES, GraspCase, contact_delay_s, format_table,
                                             released, run_grasp, step_figures)
from operator_controller import ControllerParameters
from operator_controller.grasp import RELEASE

# Known miss, kept visible: with the paper's loop driving the approach, the first force step
# of the soft object at 2.83 rad on a 20 % stiffer plant settles in 1.14 s (docs/grip.md).
SLOW_FIRST_STEP = pytest.mark.xfail(strict=True, reason='first force step settles in 1.14 s '
                                    'with the default approach loop (> 1.0 s)')
PICKED = [pytest.param(c, marks=SLOW_FIRST_STEP) if c.name.startswith('soft 10 N/m, 2.83')
          else c for c in CASES if c.name in (
              'rigid, 1.37 rad', 'soft 2 N/m, 2 rad',
              'soft 10 N/m, 2.83 rad, E x1.2, p_dead -1 kPa',
              'rigid, 2 rad, E x0.8, p_dead -1 kPa')]


@pytest.mark.parametrize('case', PICKED, ids=lambda c: c.name)
def test_grasp_meets_the_acceptance_headless(case):
    run = run_grasp(case)
    assert 0.0 <= contact_delay_s(run) <= 0.3
    figures = step_figures(run)
    assert len(figures) == len(case.force_steps_n)
    for f in figures:
        assert f.settling_time_s <= 1.0, f
        assert f.overshoot_fraction <= 0.10, f
        assert f.estimate_error_fraction <= 0.10, f
    assert not run.force_cap_exceeded and released(run)
    assert run.command_pa.max() <= 60e3 and run.command_pa.min() >= 0.0
    assert [e.to_state for e in run.events] == ['approach', 'grip', 'release', 'track']


def test_object_removed_mid_grip_vents_and_does_not_run_away():
    case = GraspCase('rigid, removed at 9 s', remove_object_at_s=9.0)
    run = run_grasp(case)
    release = [e for e in run.events if e.to_state == RELEASE][0]
    assert 'contact lost' in release.reason or 'past the contact' in release.reason
    assert 9.0 < release.time_s <= 9.5
    after = run.time_s > release.time_s
    assert run.command_pa[after][0] == 0.0
    # then angle tracking of the same reference (3 rad, held by about 13.3 kPa): never
    # towards the clamp (the default loop's approach from the vent peaks near 14.4 kPa)
    clamp = ControllerParameters().max_pressure_pa
    assert run.command_pa[after].max() < 0.95 * clamp and np.all(run.fine_force_n[-100:] == 0.0)


def test_the_table_has_a_row_per_run():
    runs = [run_grasp(GraspCase('short', force_steps_n=(0.3e-3,), hold_s=1.0))]
    text = format_table(runs)
    assert text.count('\n') == 2 and '| short |' in text and 'NO' not in text
    assert not math.isnan(contact_delay_s(runs[0]))
