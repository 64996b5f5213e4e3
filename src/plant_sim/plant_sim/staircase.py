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

"""Staircase reference across the range and its per-step metrics (pure, no ROS).

The main job's scenario: the reference steps through levels up and down, e.g.
0.5, 1, 2, 3, 4, the reachable maximum, 2.5, 0.5 rad, holding each for
dwell_s. The same functions serve the headless loop (plant_sim.closed_loop)
and recorded runs (bags): they take plain time arrays, the measured or true
angle, and the schedule (level start times and levels).

Per-step metrics (`step_table`), for step i from level L_{i-1} to L_i
(L_{-1} = initial_rad) over the window [t_i, t_{i+1}) (the last one to the
end of the record), time measured from t_i, computed by
plant_sim.metrics.step_metrics on the deviation from L_{i-1}:

- settling_time_s: first time after which |angle - L_i| stays within the
  band until the end of the window; band = max(band_fraction |L_i - L_{i-1}|,
  min_band_rad), default max(2 % of the step, 0.02 rad); the entry is
  interpolated linearly between the last sample outside and the first inside;
  inf if the window ends outside the band.
- overshoot_fraction: max(0, largest excursion beyond L_i in the direction of
  the step) / |L_i - L_{i-1}|.
- steady_state_error_rad: mean |L_i - angle| over the last 10 % of the window.
- peak_pressure_pa: max of the pressure samples in the window (NaN without);
  run_staircase passes the commands, as the bag analysis (actuator_bringup)
  reports the peak commanded pressure.
- reachable: whether the level is reachable (see `reachable_max_rad`);
  acceptance counts only reachable levels.
"""

import math
from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

from .closed_loop import DEFAULT_COMMAND_LATENCY_S, ClosedLoopResult, run_closed_loop
from .dynamics import PlantSimulator
from .metrics import step_metrics

#: Levels of the main job's staircase; None stands for the reachable maximum.
STAIRCASE_LEVELS_RAD = (0.5, 1.0, 2.0, 3.0, 4.0, None, 2.5, 0.5)
#: Settling band: max(BAND_FRACTION |step|, MIN_BAND_RAD).
BAND_FRACTION = 0.02
MIN_BAND_RAD = 0.02


@dataclass(frozen=True)
class Schedule:
    """Piecewise-constant reference: level i [rad] from step_times_s[i] [s] on."""

    step_times_s: tuple
    levels_rad: tuple
    initial_rad: float = 0.0
    end_s: float = math.inf

    def __post_init__(self):
        if len(self.step_times_s) != len(self.levels_rad) or not self.levels_rad:
            raise ValueError(f'need as many step times as levels (>= 1), got '
                             f'{len(self.step_times_s)} and {len(self.levels_rad)}')
        values = [float(v) for v in (*self.step_times_s, *self.levels_rad, self.initial_rad)]
        if not all(math.isfinite(v) for v in values):
            raise ValueError('step times, levels and the initial level must be finite')
        if any(b <= a for a, b in zip(self.step_times_s, self.step_times_s[1:])):
            raise ValueError(f'step times must increase strictly, got {self.step_times_s!r}')
        if not self.end_s > self.step_times_s[-1]:
            raise ValueError(f'end_s ({self.end_s!r}) must be after the last step time')

    def reference_rad(self, time_s):
        """Return the reference at time_s [s] (a float or array), initial_rad before any step."""
        t = np.asarray(time_s, dtype=float)
        idx = np.searchsorted(np.asarray(self.step_times_s, dtype=float), t, side='right') - 1
        table = np.asarray((self.initial_rad, *self.levels_rad), dtype=float)
        value = table[idx + 1]
        return float(value) if np.ndim(time_s) == 0 else value

    __call__ = reference_rad

    @property
    def duration_s(self) -> float:
        return self.end_s

    def steps(self):
        """Return [(start_s, end_s, from_rad, to_rad)] of every step, in order."""
        ends = (*self.step_times_s[1:], self.end_s)
        froms = (self.initial_rad, *self.levels_rad[:-1])
        return list(zip(self.step_times_s, ends, froms, self.levels_rad))


def staircase(max_reachable_rad: float, dwell_s: float = 3.0,
              levels: Sequence[Optional[float]] = STAIRCASE_LEVELS_RAD,
              start_s: float = 0.0, initial_rad: float = 0.0) -> Schedule:
    """Return the staircase of `levels` (None -> max_reachable_rad), each held dwell_s [s].

    Levels above max_reachable_rad stay in the schedule (the table marks them
    unreachable); the first step is at start_s, the schedule ends after the
    last dwell.
    """
    if not (math.isfinite(dwell_s) and dwell_s > 0):
        raise ValueError(f'dwell_s must be > 0, got {dwell_s!r}')
    resolved = tuple(float(max_reachable_rad) if v is None else float(v) for v in levels)
    times = tuple(start_s + i * dwell_s for i in range(len(resolved)))
    return Schedule(times, resolved, float(initial_rad), start_s + len(resolved) * dwell_s)


@dataclass(frozen=True)
class StepResult:
    """Metrics of one step of a schedule (definitions in the module docstring)."""

    start_s: float
    from_rad: float
    to_rad: float
    band_rad: float
    settling_time_s: float
    overshoot_fraction: float
    steady_state_error_rad: float
    peak_pressure_pa: float
    reachable: bool = True


def step_band_rad(from_rad: float, to_rad: float, band_fraction: float = BAND_FRACTION,
                  min_band_rad: float = MIN_BAND_RAD) -> float:
    """Settling band of a step [rad]: max(band_fraction |to - from|, min_band_rad)."""
    return max(band_fraction * abs(to_rad - from_rad), min_band_rad)


def step_table(time_s, angle_rad, schedule: Schedule, pressure_pa=None,
               band_fraction: float = BAND_FRACTION, min_band_rad: float = MIN_BAND_RAD,
               max_reachable_rad: float = math.inf) -> list:
    """Per-step metrics [StepResult] of a record sampled at time_s [s] against schedule.

    angle_rad [rad] (true or measured) and pressure_pa [Pa] (optional) have one
    value per time; non-finite samples are skipped. A step whose window holds
    fewer than two samples is reported with NaN metrics. Levels above
    max_reachable_rad are marked reachable=False.
    """
    t = np.asarray(time_s, dtype=float).ravel()
    y = np.asarray(angle_rad, dtype=float).ravel()
    p = None if pressure_pa is None else np.asarray(pressure_pa, dtype=float).ravel()
    if y.shape != t.shape or (p is not None and p.shape != t.shape):
        raise ValueError(f'time_s, angle_rad (and pressure_pa) must have equal lengths, got '
                         f'{t.size}, {y.size}' + ('' if p is None else f', {p.size}'))
    out = []
    for start, end, low, high in schedule.steps():
        band = step_band_rad(low, high, band_fraction, min_band_rad)
        reachable = high <= max_reachable_rad
        inside = (t >= start) & (t < end) & np.isfinite(y)
        if np.count_nonzero(inside) < 2 or high == low:
            out.append(StepResult(start, low, high, band, math.nan, math.nan, math.nan,
                                  math.nan, reachable))
            continue
        delta = high - low
        m = step_metrics(t[inside] - start, y[inside] - low, delta,
                         None if p is None else p[inside],
                         band_fraction=band / abs(delta))
        out.append(StepResult(start, low, high, band, m.settling_time_s, m.overshoot_fraction,
                              m.steady_state_error_rad, m.peak_pressure_pa, reachable))
    return out


def counted_steps(results: Sequence[StepResult]) -> list:
    """Return the steps acceptance counts: reachable, and a real step (the level changed)."""
    return [r for r in results if r.reachable and r.to_rad != r.from_rad]


def worst_step(results: Sequence[StepResult]):
    """Return the worst settling time [s], overshoot fraction and steady-state error [rad].

    Over counted_steps; a step without a settling time counts as never settled (inf).
    """
    chosen = counted_steps(results)
    if not chosen:
        return (math.nan, math.nan, math.nan)
    settle = max((math.inf if math.isnan(r.settling_time_s) else r.settling_time_s)
                 for r in chosen)
    return (settle, max(r.overshoot_fraction for r in chosen),
            max(r.steady_state_error_rad for r in chosen))


def format_step_table(rows: dict) -> str:
    """Markdown: one line per (case, step); rows = {case name: [StepResult]}."""
    lines = ['| case | step [rad] | band [rad] | settling [s] | overshoot [%] | '
             'steady-state error [rad] | peak pressure [kPa] |',
             '|---|---|---:|---:|---:|---:|---:|']
    for name, results in rows.items():
        for r in results:
            step = f'{r.from_rad:g} -> {r.to_rad:.3g}' + ('' if r.reachable else ' (unreachable)')
            settle = ('never' if math.isinf(r.settling_time_s) else
                      '-' if math.isnan(r.settling_time_s) else f'{r.settling_time_s:.2f}')
            peak = '-' if math.isnan(r.peak_pressure_pa) else f'{r.peak_pressure_pa / 1e3:.2f}'
            lines.append(f'| {name} | {step} | {r.band_rad:.3f} | {settle} | '
                         f'{100 * r.overshoot_fraction:.1f} | {r.steady_state_error_rad:.4f} | '
                         f'{peak} |')
    return '\n'.join(lines)


def floor_level_rad(angle_rad: float, resolution_rad: float = 0.01) -> float:
    """angle_rad rounded DOWN to resolution_rad: the staircase's 'reachable maximum' level.

    Just below the limit so that the level is accepted by a strict check and
    the controller keeps some authority at the clamp.
    """
    return math.floor(float(angle_rad) / resolution_rad + 1e-9) * resolution_rad


def true_reachable_max_rad(plant: PlantSimulator, max_pressure_pa: float) -> float:
    """Largest angle the TRUE plant holds at rest under max_pressure_pa [Pa] (its static law)."""
    return plant.static_angle_rad(min(float(max_pressure_pa), plant.params.max_setpoint_pa))


def clip_levels(schedule: Schedule, max_level_rad: float) -> Schedule:
    """Return the schedule with every level above max_level_rad [rad] replaced by max_level_rad.

    How a plant set runs one staircase on plants of different reach: a stiff
    plant (E x1.4) under the pressure limit cannot reach the nominal maximum,
    so its levels beyond its own reach become its reachable maximum; a level
    that equals the one before after clipping is no step (counted_steps skips it).
    """
    top = float(max_level_rad)
    if not math.isfinite(top) or top <= 0.0:
        raise ValueError(f'max_level_rad must be finite and > 0, got {max_level_rad!r}')
    return Schedule(schedule.step_times_s, tuple(min(v, top) for v in schedule.levels_rad),
                    min(schedule.initial_rad, top), schedule.end_s)


def run_staircase(plant: PlantSimulator, controller, schedule: Schedule,
                  camera_period_s: float = 0.1,
                  command_latency_s: float = DEFAULT_COMMAND_LATENCY_S,
                  max_pressure_pa: float = math.inf, reachable_margin_rad: float = 0.02,
                  late_samples: int = 1, jitter_s: float = 0.0, jitter_seed: int = 0):
    """Headless staircase: (ClosedLoopResult, [StepResult]) on the TRUE angle, peak command.

    Runs run_closed_loop from t = 0 to the end of the schedule (the last
    sample before schedule.end_s). A level counts as reachable if it lies at
    least reachable_margin_rad below what the true plant holds at
    max_pressure_pa [Pa] (the controller's clamp); pass the same schedule and
    this function's arguments to compare with a recorded run (step_table).
    late_samples, jitter_s, jitter_seed: see plant_sim.closed_loop.run_closed_loop.
    """
    samples = int(math.floor((schedule.end_s - 1e-9) / camera_period_s))
    result: ClosedLoopResult = run_closed_loop(
        plant, controller, schedule, samples * camera_period_s, camera_period_s,
        command_latency_s=command_latency_s, late_samples=late_samples, jitter_s=jitter_s,
        jitter_seed=jitter_seed)
    reach = true_reachable_max_rad(plant, max_pressure_pa) - reachable_margin_rad
    return result, step_table(result.time_s, result.angle_true_rad, schedule, result.command_pa,
                              max_reachable_rad=reach)
