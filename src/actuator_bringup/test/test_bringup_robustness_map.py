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

"""The plant-set evaluation and the robustness map on a couple of plants (headless)."""

import json
import math

import pytest

from operator_controller import ControllerParameters, make_controller
from actuator_bringup import plant_set, robustness_map
from plant_sim import uncertainty


def test_run_plant_clips_a_stiff_plants_levels_to_its_reach():
    params = ControllerParameters()
    stiff = plant_set.run_plant(params, uncertainty.nominal().replace(e_factor=1.4))
    nominal = plant_set.run_plant(params, uncertainty.nominal())
    assert stiff.top_rad < nominal.top_rad <= params.max_reference_rad
    assert all(s.reachable for s in stiff.steps)
    assert max(s.to_rad for s in stiff.steps) == stiff.top_rad
    assert math.isfinite(nominal.settling_s) and nominal.overshoot < 0.05


def test_summary_counts_passes():
    params = ControllerParameters()
    runs = plant_set.run_set(params, [uncertainty.nominal().replace(e_factor=0.8),
                                      uncertainty.nominal().replace(late_samples=3,
                                                                    regulator_time_constant_s=0.15)])
    s = plant_set.summarise(runs)
    assert s.plants == 2 and s.passed == sum(r.passed for r in runs)
    assert s.worst_settling_s >= s.median_settling_s


def test_the_oracle_feedforward_alone_passes_where_the_feedback_fails():
    """docs/controller.md section 0.7: F exact settles the plant; the shipped feedback does not.

    A stiff, late tuning plant (E x1.36, dead zone 3.2 kPa, 3 samples late): with F set
    to its true line and no feedback every step settles; the same F with the default's
    feedback misses 1.5 s; F 5 % off without feedback never settles (no integral).
    """
    params = ControllerParameters()
    case = uncertainty.tuning_set(96)[63]
    assert (round(case.e_factor, 2), case.late_samples) == (1.36, 3)
    alone = plant_set.oracle_run(params, case, feedback=False)
    assert alone.passed and alone.sse_rad < 0.01, alone
    with_feedback = plant_set.oracle_run(params, case)
    assert not with_feedback.passed and with_feedback.settling_s > plant_set.SETTLE_LIMIT_S
    off = plant_set.oracle_run(params, case, feedback=False, gain_error=0.05)
    assert not off.passed and off.sse_rad > 0.02
    g, b = plant_set.true_line(case, params.actuator.dead_zone_pa)
    assert (g, b) == (case.e_factor, case.dead_zone_pa - 2000.0)


def test_an_integral_held_in_transit_keeps_a_right_f_and_needs_it():
    """docs/controller.md section 0.7: the feedback that leaves a right F's transient alone.

    The same plant: with F exact and the integral held while M is in transit it settles
    within 1 s; the same gate with F 10 % off, or with the default's own F (prior,
    calibrated at rest), does not settle within 1.5 s.
    """
    params = ControllerParameters()
    case = uncertainty.tuning_set(96)[63]
    gated = plant_set.oracle_run(params, case, integral_gate_pa=100.0)
    assert gated.passed and gated.settling_s < 1.0, gated
    off = plant_set.oracle_run(params, case, integral_gate_pa=100.0, gain_error=0.10)
    assert not off.passed and off.settling_s > plant_set.SETTLE_LIMIT_S
    own = plant_set.oracle_run(params, case, integral_gate_pa=100.0, true_feedforward=False)
    assert not own.passed and own.settling_s > plant_set.SETTLE_LIMIT_S
    # Without the gate and with its own F it is the loop without the bank (the same run).
    ungated = plant_set.oracle_run(params, case, true_feedforward=False)
    assert ungated.settling_s == plant_set.run_plant(params.replace(model_bank=False),
                                                     case).settling_s


def test_the_gated_tracker_adds_nothing_while_held():
    tracker = plant_set._GatedTracker(0.5, 2.0, 0.1)
    tracker.step(100.0)
    assert tracker.integral == 20.0
    tracker.held = True
    assert tracker.output(100.0) == 0.5 * 100.0 + 20.0
    tracker.step(100.0)
    assert tracker.integral == 20.0


def test_map_runs_every_mode_and_draws(tmp_path):
    result = robustness_map.compute_map(('operator', 'linearised_pi'), (1.0,), 'late_samples',
                                        (1, 2), dwell_s=2.0)
    assert result.settling_s['operator'].shape == (2, 1)
    path = robustness_map.draw_map(result, tmp_path / 'map.png')
    assert path.stat().st_size > 1000
    assert json.loads(json.dumps(result.to_json()))['y_values'] == [1, 2]
    assert robustness_map.main(['--modes', 'pi', '--y', 'jitter', '--y-values', '0',
                                '--e-factors', '1.0', '--dwell', '2',
                                '--out', str(tmp_path / 'cli.png')]) == 0
    assert (tmp_path / 'cli.json').is_file()


def test_report_map_is_small_and_marks_failures(tmp_path, monkeypatch):
    """The main job's map: the REPORT_GRID for the default and the baseline, PNG + JSON + text.

    The text table's cells carry * exactly where a plant fails the acceptance. The grid is
    cut to its corners here (8 staircases instead of 18): what is checked is how report_map
    reads and prints whatever grid it is given, and the corners hold passes and failures.
    """
    full = robustness_map.REPORT_GRID
    monkeypatch.setattr(robustness_map, 'REPORT_GRID', {
        **full, 'x_values': full['x_values'][::len(full['x_values']) - 1],
        'y_values': full['y_values'][::len(full['y_values']) - 1]})
    text, path = robustness_map.report_map(tmp_path)
    grid = robustness_map.REPORT_GRID
    assert len(grid['x_values']) == len(grid['y_values']) == 2
    assert path.exists() and path.with_suffix('.json').exists()
    data = json.loads(path.with_suffix('.json').read_text())
    assert data['modes'] == ['operator', 'linearised_pi']
    assert data['y_values'] == list(grid['y_values'])
    rows = [line for line in text.splitlines() if line.startswith('| ') and 'E x' not in line]
    assert len(rows) == 2 * len(grid['y_values'])
    verdicts = set()
    for mode_index, mode in enumerate(data['modes']):
        for i, _y in enumerate(data['y_values']):
            cells = rows[mode_index * len(grid['y_values']) + i].split('|')[2:-1]
            for j, cell in enumerate(cells):
                t, o = data['settling_s'][mode][i][j], data['overshoot'][mode][i][j]
                failed = t is None or t > 1.5 or o > 0.05
                assert cell.strip().endswith('*') == failed, (mode, i, j, cell)
                verdicts.add(failed)
    assert verdicts == {True, False}     # both kinds of cell were printed and checked


def test_report_single_names_the_mode_of_the_loop_that_ran(tmp_path):
    """The Fig. 14 line of a single run reads the mode from the scenario's loop parameters.

    That is LoopParameters.controller; it gives the A = 0 reading for the default loop.
    """
    from types import SimpleNamespace

    import numpy as np

    from actuator_bringup import run_report
    from actuator_bringup.reference_plan import loop_parameters
    from actuator_bringup.scenario import load_scenario
    scenario = load_scenario('robust_exact')
    result = SimpleNamespace(scenario=scenario, notes={}, lipschitz=(np.zeros(2), np.zeros(2)),
                             params=loop_parameters(scenario), timing=None, bag_dir=tmp_path)
    lines = []
    run_report.report_single(result, log=lines.append)
    assert '(mode operator)' in lines[0] and 'A = 0' in lines[0]


def test_scheduled_loops_are_stable_at_every_corner_of_the_set():
    """The default's scheduled C at every corner of the declared set (and the rig) is stable.

    operator_loop.scheduled_design on the earliest onset each corner can show: every
    sampled PI loop contracts; and the schedule matters: the fast gains of a 1-sample
    onset would not hold a soft plant 3 samples late.
    """
    from operator_controller.operator_loop import scheduled_design
    from operator_controller.stability import LagModel, pi_loop_spectral_radius
    params = ControllerParameters()
    rows = plant_set.scheduled_margins(params)
    assert {row[0] for row in rows} == {'set', 'rig'}
    assert {row[1] for row in rows if row[0] == 'set'} == {1, 2, 3}
    assert max(row[4] for row in rows) < 1.0
    # The set's onsets are never below d + 1 (causality).
    assert all(row[3] >= row[1] + 1 for row in rows)
    kp, ki, _ = scheduled_design(params, 1)
    assert pi_loop_spectral_radius(kp, ki, 0.1, 1 / 0.6, LagModel(0.15, 0.03, 15.0, 1.0),
                                   0.024, 3) > 1.0


def test_f_and_m_from_the_model_bank_settle_where_the_loop_without_it_does_not():
    """docs/controller.md section 0.9: what the oracle asks for, identified.

    The plant of the oracle tests (E x1.36, dead zone 3.2 kPa, 3 samples late: the rest
    at reference 0 does not bend it, so the bank learns it in the first step): the
    default (F and M from the bank) settles every step within 1.5 s and 5 %, where the
    loop without the bank misses. The bank's fit is near the plant's truth, which the
    loop never reads.
    """
    params = ControllerParameters()
    case = uncertainty.tuning_set(96)[63]
    assert case.dead_zone_pa > 3100.0   # not bent at rest: learnt in the first step
    loop = make_controller(params)
    run = plant_set._staircase_run(params, case, loop, 0.1, plant_set.DWELL_S,
                                   plant_set.DEFAULT_COMMAND_LATENCY_S)
    assert run.passed, run
    assert run.settling_s == plant_set.run_plant(params, case).settling_s
    assert not plant_set.run_plant(params.replace(model_bank=False), case).passed
    assert loop.bank_fit.slope == pytest.approx(case.e_factor, rel=0.05)
    assert loop.bank_fit.dead_zone_pa == pytest.approx(case.dead_zone_pa, abs=300.0)
