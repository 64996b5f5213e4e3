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

"""Staircase analysis of a recorded run, its loop timing and its headless twin (pure).

The 'recording' here is itself a headless run, written out the way a bag
records a DDS run (receive times, the reference at its publish times, the
command one latency after its frame), with the camera at a phase within the
period: the twin must then reproduce its per-step table.
"""

import math
import warnings

import numpy as np
import pytest

from actuator_bags.bag_export import Signals
from actuator_bringup import staircase_analysis as sa
from actuator_bringup.reference_plan import loop_parameters, plan_reference
from actuator_bringup.scenario import load_scenario
from operator_controller import make_controller
from plant_sim.closed_loop import run_closed_loop
from plant_sim.dynamics import PlantSimulator
from plant_sim.staircase import Schedule

PERIOD_S = 0.1
LATENCY_S = 0.009
ESTIMATE_DELAY_S = 0.005


def recorded(scenario, lead_s=4.963, dwell_s=2.0, noise_std_rad=0.0):
    """Write a headless run of the scenario out as a bag would hold it.

    Frames at k PERIOD_S - lead_s on the record's time axis (t = 0: the first
    reference), so their phase is (-lead_s) mod PERIOD_S. The default lead is the rest
    the headless twin takes at reference 0 on that phase (the model bank's record starts
    with it, so the two first steps are the same loop only after the same rest).
    """
    from dataclasses import replace
    scenario = scenario.replace(dwell_s=dwell_s, duration_s=dwell_s * len(scenario.levels))
    params = loop_parameters(scenario)
    plan = plan_reference(scenario, params)
    schedule = plan.schedule
    plant = PlantSimulator(replace(params.plant, noise_std_rad=noise_std_rad, seed=3))
    with warnings.catch_warnings():
        warnings.simplefilter('ignore')
        res = run_closed_loop(plant, make_controller(params.controller),
                              lambda h: schedule.reference_rad(h - lead_s),
                              schedule.end_s + lead_s, PERIOD_S, command_latency_s=LATENCY_S)
    t = res.time_s - lead_s
    publish = sorted(set(schedule.step_times_s) | set(np.arange(0.0, schedule.end_s, 0.5)))
    series = {'plant/angle_true': (t, res.angle_true_rad),
              'plant/pressure': (t + 1e-4, res.pressure_pa),
              'actuator/angle': (t + ESTIMATE_DELAY_S, res.angle_measured_rad),
              'actuator/pressure_cmd': (t + LATENCY_S, res.command_pa),
              'actuator/angle_ref': (np.array(publish),
                                     np.array([schedule.reference_rad(p) for p in publish]))}
    return Signals('recorded', 0, series), params, plan, res


def test_recorded_schedule_keeps_one_step_per_planned_level_with_a_held_one():
    signals, _params, plan, _res = recorded(load_scenario('staircase_stand_in'))
    assert plan.left_out == (4,)
    schedule = sa.recorded_schedule(signals, plan.schedule)
    assert schedule.levels_rad == plan.schedule.levels_rad
    np.testing.assert_allclose(schedule.step_times_s, plan.schedule.step_times_s, atol=1e-12)
    assert len(sa.recorded_schedule(signals).levels_rad) == 7    # without the plan: changes only
    bad = Schedule(plan.schedule.step_times_s, plan.schedule.levels_rad[::-1], 0.0,
                   plan.schedule.end_s)
    with pytest.raises(ValueError, match='not the planned'):
        sa.recorded_schedule(signals, bad)


@pytest.mark.parametrize('times, want', [([0.037, 0.137, 0.237], 0.037),
                                         ([0.099, 0.201, 0.3995], 0.0),
                                         ([0.5, 0.6, 0.7], 0.0)])
def test_frame_phase_is_circular(times, want):
    got = sa.frame_phase_s(times, PERIOD_S)
    assert min(abs(got - want), PERIOD_S - abs(got - want)) < 2e-3


def test_loop_timing_of_a_recording():
    signals, _params, _plan, _res = recorded(load_scenario('staircase'), noise_std_rad=0.004)
    timing = sa.loop_timing(signals, PERIOD_S)
    assert timing.latency_source == 'true-angle arrival'
    assert timing.latency_s == pytest.approx(LATENCY_S, abs=1e-9)
    assert timing.phase_s == pytest.approx((-4.963) % PERIOD_S, abs=1e-6)
    assert timing.noise_std_rad == pytest.approx(0.004, rel=0.15)
    # A few estimates paired with the wrong frame (0.5 rad off) do not move it.
    t_est, y_est = signals.get('actuator/angle')
    y_bad = y_est.copy()
    y_bad[[40, 90]] += 0.5
    bad = Signals('bad', 0, dict(signals.series, **{'actuator/angle': (t_est, y_bad)}))
    assert sa.loop_timing(bad, PERIOD_S).noise_std_rad == pytest.approx(timing.noise_std_rad,
                                                                       rel=0.05)
    stamps = signals.get('plant/angle_true')[0][::10] - 0.002      # exposure before arrival
    with_stamps = sa.loop_timing(signals, PERIOD_S, stamps)
    assert with_stamps.latency_source == 'image stamps'
    assert with_stamps.latency_s == pytest.approx(LATENCY_S + 0.002, abs=1e-9)


def test_each_frames_latency_and_those_at_a_steps_onset():
    signals, _params, _plan, _res = recorded(load_scenario('staircase'))
    frames, latency, source = sa.frame_latencies_s(signals, PERIOD_S)
    assert source == 'true-angle arrival' and frames.size == latency.size > 100
    assert np.allclose(latency, LATENCY_S)
    # Two late frames around a step at t = 2 s, one late frame long before it.
    t_cmd, cmd = signals.get('actuator/pressure_cmd')
    late = t_cmd.copy()
    for at, extra in ((1.95, 0.016), (2.05, 0.031), (0.55, 0.050)):
        late[np.argmin(np.abs(frames - at))] += extra
    slow = Signals('slow', 0, dict(signals.series, **{'actuator/pressure_cmd': (late, cmd)}))
    frames, latency, _ = sa.frame_latencies_s(slow, PERIOD_S)
    onset = sa.onset_latencies_s(frames, latency, 2.0, PERIOD_S)
    assert onset == [LATENCY_S, round(LATENCY_S + 0.016, 3), round(LATENCY_S + 0.031, 3)]
    # Frames fall at 1.937, 2.037, 2.137 s (the recording's phase): one before the step.
    assert sa.onset_latencies_s(frames, latency, 2.0, PERIOD_S, frames_after=0) == [
        round(LATENCY_S + 0.016, 3)]
    assert sa.onset_latencies_s(frames, latency, 99.0, PERIOD_S) == []
    # A command a period or more after its frame belongs to a later frame: not a latency.
    stale = t_cmd.copy()
    stale[np.argmin(np.abs(frames - 2.05))] += PERIOD_S
    dropped = Signals('stale', 0, dict(signals.series, **{'actuator/pressure_cmd': (stale,
                                                                                     cmd)}))
    assert np.all(sa.frame_latencies_s(dropped, PERIOD_S)[1] < PERIOD_S)


def test_the_latency_spread_is_the_runs_own_around_its_median():
    signals, _params, _plan, _res = recorded(load_scenario('staircase'))
    timing = sa.loop_timing(signals, PERIOD_S)
    from dataclasses import replace
    jittery = replace(timing, latency_s=0.020, latency_p90_s=0.031)
    spread = sa.latency_spread_s(jittery)
    assert len(spread) == 9 and spread[4] == pytest.approx(0.020)
    assert spread[0] == pytest.approx(0.009) and spread[-1] == pytest.approx(0.031)
    assert sa.latency_spread_s(replace(jittery, latency_s=0.005))[0] == 0.0   # never < 0
    assert sa.latency_spread_s(replace(jittery, latency_p90_s=math.nan)) == [0.020]
    assert sa.latency_spread_s(replace(jittery, latency_s=math.nan)) == [0.0]


@pytest.mark.parametrize('name', ['staircase', 'staircase_stand_in', 'staircase_pi'])
def test_the_twin_reproduces_the_recorded_table(name):
    signals, params, plan, _res = recorded(load_scenario(name))
    schedule = sa.recorded_schedule(signals, plan.schedule)
    steps = sa.run_steps(signals, schedule, plan.reach.top_rad)
    _twin_res, twin = sa.headless_twin(params, schedule, sa.loop_timing(signals, PERIOD_S),
                                       plan.reach.top_rad)
    assert len(steps) == len(twin) == 8
    for a, b in zip(steps, twin):
        assert (a.from_rad, a.to_rad) == (b.from_rad, b.to_rad)
        if a.to_rad == a.from_rad:
            assert math.isnan(a.settling_time_s) and math.isnan(b.settling_time_s)
            continue
        # The same loop on the same camera phase, after the same rest at reference 0.
        assert b.settling_time_s == pytest.approx(a.settling_time_s, abs=0.01)
        assert b.overshoot_fraction == pytest.approx(a.overshoot_fraction, abs=0.005)
        assert b.peak_pressure_pa == pytest.approx(a.peak_pressure_pa, rel=0.01)


def test_without_the_phase_the_twin_is_off_by_up_to_a_period():
    """Why the phase matters: the same record, the twin's frames on the step times."""
    from dataclasses import replace
    signals, params, plan, _res = recorded(load_scenario('staircase'), lead_s=4.93)
    schedule = sa.recorded_schedule(signals, plan.schedule)
    steps = sa.run_steps(signals, schedule, plan.reach.top_rad)
    timing = sa.loop_timing(signals, PERIOD_S)
    _r, matched = sa.headless_twin(params, schedule, timing, plan.reach.top_rad)
    _r, unmatched = sa.headless_twin(params, schedule, replace(timing, phase_s=0.0),
                                     plan.reach.top_rad)
    off = [abs(a.settling_time_s - b.settling_time_s) for a, b in zip(steps, unmatched)]
    on = [abs(a.settling_time_s - b.settling_time_s) for a, b in zip(steps, matched)]
    assert max(on) < 0.01 < 0.05 < max(off) < PERIOD_S + 0.01


def test_tables_name_left_out_levels_and_the_step_actually_made():
    signals, _params, plan, _res = recorded(load_scenario('staircase_stand_in'))
    steps = sa.run_steps(signals, sa.recorded_schedule(signals, plan.schedule),
                         plan.reach.top_rad)
    text = sa.format_steps({'stand_in': steps}, plan.requested, {'stand_in': plan.left_out})
    rows = text.splitlines()
    assert len(rows) == 2 + 8
    assert rows[2 + 4].endswith('| left out |')                   # 3 -> 4: not published
    assert f'(3 -> {plan.reach.top_rad:g})' in rows[2 + 5]      # then 3 -> max, from 3
    worst = sa.format_worst([('stand_in', 'DDS', 1.0, steps)])
    assert '| stand_in | DDS | x1.0 |' in worst and '| 7 |' in worst
