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

"""Headless controller study: the staircase for three controllers, three E, three rates (no rclpy).

The comparison on the project's rig, with plant_sim's headless loop
(plant_sim.closed_loop: regulator lag 0.05 s, tube delay 0.02 s, bending
30 rad/s zeta 0.7, dead zone 2 kPa, camera noise 0.005 rad, the frame ->
command latency of DDS):

* 'operator': the default loop (mode operator, OperatorLoopController) on
  the bellows model (eq. 10), with its defaults;
* 'stand_in': the same loop on the previous-model stand-in (Hooke's law
  in the same moment balance, slope fitted to eq. 10 up to the pressure
  limit; docs/controller.md, "The previous-model stand-in");
* 'pi': the baseline PI.

Every case gets the same staircase (plant_sim.staircase: 0.5, 1, 2, 3, 4,
the reachable maximum rounded down to 0.01 rad, 2.5, 0.5 rad, DWELL_S each,
after plant_set.PRE_ROLL_S at reference 0 as over DDS)
and the same clamp [0, p_dead + 0.95 p_crit of the nominal bellows model];
a level above what a controller's own model reaches under that clamp is
refused, as the node would (the controller keeps the previous level).

`tune` applies TUNING_RULE, the procedure the baseline PI's defaults come
from (the operator loop's defaults come from benchmarks/tune_robust.py on
the tuning plants of the declared set); `run_case` is what the benchmark,
the report and the tests use, and what a DDS comparison can reuse with the
same schedule.
"""

from __future__ import annotations

import itertools
import math
import warnings
from dataclasses import dataclass

from actuator_model import TABLE1
from actuator_model.rig import NOMINAL_DEAD_ZONE_PA
from actuator_bringup.plant_set import PRE_ROLL_S
from operator_controller import ControllerParameters, make_controller
from plant_sim.closed_loop import DEFAULT_COMMAND_LATENCY_S
from plant_sim.dynamics import PlantParameters, PlantSimulator
from plant_sim.staircase import (BAND_FRACTION, MIN_BAND_RAD, STAIRCASE_LEVELS_RAD, Schedule,
                                 counted_steps, floor_level_rad, run_staircase, staircase,
                                 worst_step)

NOMINAL = TABLE1.replace(dead_zone_pa=NOMINAL_DEAD_ZONE_PA)
E_FACTORS = (0.8, 1.0, 1.2)
RATES_HZ = (10.0, 30.0, 100.0)
DWELL_S = 4.0
NOISE_STD_RAD = 0.005
SEED = 1
#: Acceptance on the rig (headless here): worst settling time per camera rate [s],
#: overshoot and steady-state error on every reachable step.
ACCEPT_SETTLING_S = {10.0: 1.0, 30.0: 0.6, 100.0: 1.0}
ACCEPT_OVERSHOOT = 0.05
ACCEPT_SSE_RAD = 0.01

#: The per-step metrics, printed next to every staircase table.
DEFINITIONS = (
    f'Per step i from level L(i-1) to L(i), time from the step: settling = first time after '
    f'which |angle - L(i)| stays within max({100 * BAND_FRACTION:g} % of |L(i) - L(i-1)|, '
    f'{MIN_BAND_RAD:g} rad) until the next step (entry interpolated linearly between samples; '
    f'"never" if the window ends outside); overshoot = largest excursion beyond L(i) in the '
    f'step\'s direction / |step|; steady-state error = mean |L(i) - angle| over the last 10 % of '
    f'the window; peak = largest pressure command in the window. Metrics on the TRUE angle at '
    f'the camera samples (plant_sim.staircase). "refused": above what the controller\'s own model '
    f'reaches under the clamp (it keeps the previous level); "unreachable": the true plant '
    f'cannot hold the level under the clamp (not counted).')

CASES = {
    'operator': ControllerParameters(actuator=NOMINAL),
    'stand_in': ControllerParameters(actuator=NOMINAL, design_model='hooke_fit'),
    'pi': ControllerParameters(mode='pi', actuator=NOMINAL),
}
CASE_TITLES = {'operator': 'operator loop (bellows model, eq. 10)',
               'stand_in': 'operator loop on the previous-model stand-in (Hooke)',
               'pi': 'baseline PI'}


def nominal_schedule(dwell_s: float = DWELL_S) -> Schedule:
    """Return the staircase with the nominal model's reachable maximum at the default clamp."""
    params = CASES['operator']
    return staircase(floor_level_rad(params.max_reference_rad), dwell_s, start_s=PRE_ROLL_S)


def accepted_schedule(params: ControllerParameters, schedule: Schedule) -> Schedule:
    """Return the schedule with each level the controller refuses replaced by the one before."""
    top = params.max_reference_rad
    levels, previous = [], schedule.initial_rad
    for level in schedule.levels_rad:
        previous = level if level <= top else previous
        levels.append(previous)
    return Schedule(schedule.step_times_s, tuple(levels), schedule.initial_rad, schedule.end_s)


def true_actuator(e_factor: float):
    """Return the nominal actuator with its Young's modulus times e_factor."""
    return NOMINAL.replace(youngs_modulus_pa=e_factor * NOMINAL.youngs_modulus_pa)


@dataclass(frozen=True)
class CaseRun:
    """One headless staircase: the records, the per-step table and what was refused."""

    result: object
    steps: list
    schedule: Schedule
    refused: tuple


def run_case(params: ControllerParameters, e_factor: float = 1.0, rate_hz: float = 10.0,
             latency_s: float = DEFAULT_COMMAND_LATENCY_S, seed: int = SEED,
             noise_std_rad: float = NOISE_STD_RAD, dwell_s: float = DWELL_S,
             static_model: str = 'bellows', true_dead_zone_pa: float = None,
             **plant_changes) -> CaseRun:
    """Run the staircase with `params` against a true plant E x e_factor (SI units).

    true_dead_zone_pa: the true plant's dead zone (None: the nominal 2 kPa);
    plant_changes: other PlantParameters fields (regulator lag, bending, ...).
    """
    period = 1.0 / rate_hz
    requested = nominal_schedule(dwell_s)
    schedule = accepted_schedule(params, requested)
    refused = tuple(i for i, (a, b) in enumerate(zip(requested.levels_rad, schedule.levels_rad))
                    if a != b)
    actuator = true_actuator(e_factor)
    if true_dead_zone_pa is not None:
        actuator = actuator.replace(dead_zone_pa=true_dead_zone_pa)
    plant = PlantSimulator(PlantParameters(
        actuator=actuator, noise_std_rad=noise_std_rad, seed=seed,
        static_model=static_model, **plant_changes))
    controller = make_controller(params.replace(sample_period_s=period))
    with warnings.catch_warnings():
        warnings.simplefilter('ignore')  # plant_sim warns once if the true plant saturates
        result, steps = run_staircase(plant, controller, schedule, period, latency_s,
                                      params.max_pressure_pa)
    return CaseRun(result, steps, schedule, refused)


def worst_over(params: ControllerParameters, conditions, **kwargs):
    """Return (settling [s], overshoot, sse [rad], unsettled steps), worst over conditions.

    conditions: iterable of dicts of run_case keyword arguments.
    """
    settle = over = sse = 0.0
    unsettled = 0
    for condition in conditions:
        run = run_case(params, **{**kwargs, **condition})
        s, o, e = worst_step(run.steps)
        settle, over, sse = max(settle, s), max(over, o), max(sse, e)
        unsettled += sum(1 for r in counted_steps(run.steps)
                         if not math.isfinite(r.settling_time_s))
    return settle, over, sse, unsettled


#: The baseline PI's tuning procedure (docs/controller.md, section 9).
TUNING_RULE = ('headless staircase (DWELL_S per level) at 10 Hz, noise 0.005 rad, seed 1, true E '
               'x0.8/1.0/1.2 and frame -> command latency 5/9/13/20 ms (the DDS medians and p99 '
               'measured, and a loaded machine); worst over these 12 runs of the reachable steps; '
               'among the grid points with worst overshoot <= 2.5 % (half the specification, '
               'margin for what the headless loop leaves out) the smallest worst settling time; '
               'if none, the smallest worst overshoot among the points that settle every step; '
               'if none, the fewest unsettled steps')
TUNING_CONDITIONS = tuple({'e_factor': e, 'latency_s': lat}
                          for e in E_FACTORS for lat in (0.005, 0.009, 0.013, 0.020))
TUNING_GRIDS = {
    'pi': {'pi_kp': (0.0, 250.0, 500.0, 750.0, 1000.0, 1500.0, 2000.0, 3000.0),
           'pi_ki': (3000.0, 4000.0, 5000.0, 6000.0, 7000.0, 8000.0, 10000.0,
                                  12000.0, 15000.0)},
}


def tuning_key(figures):
    """Return the sort key of TUNING_RULE for (settling, overshoot, sse, unsettled)."""
    settle, over, _sse, unsettled = figures
    if over <= 0.025 and unsettled == 0:
        return (0, settle, over)
    if unsettled == 0:
        return (1, over, settle)
    return (2, unsettled, over)


def tune(case: str, grid: dict = None, conditions=TUNING_CONDITIONS, progress=None):
    """Apply TUNING_RULE to CASES[case] over grid; return (best changes, figures, all points)."""
    grid = TUNING_GRIDS[case] if grid is None else grid
    names = sorted(grid)
    points = []
    for values in itertools.product(*(grid[n] for n in names)):
        changes = dict(zip(names, values))
        figures = worst_over(CASES[case].replace(**changes), conditions, rate_hz=10.0)
        points.append((changes, figures))
        if progress:
            progress(case, changes, figures)
    best = min(points, key=lambda p: tuning_key(p[1]))
    return best[0], best[1], points


def levels_label() -> str:
    """Return the staircase's levels as text ('max': the reachable maximum)."""
    return ', '.join('max' if v is None else f'{v:g}' for v in STAIRCASE_LEVELS_RAD)
