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

"""Staircase runs over DDS: the per-step table of a bag, the loop's timing, the headless twin.

No rclpy. A staircase run's bag holds the reference as the runner published
it (`actuator/angle_ref`, t = 0 its first message), the true angle
`plant/angle_true` and the pressure commands at the camera rate:

- `recorded_schedule`: the steps as they were recorded (the first message
  of each new value: when the recorder, and within a fraction of a
  millisecond the controller, got it), so the table measures from the real
  step times, not the planned ones;
- `run_steps`: plant_sim.staircase.step_table on the true angle at its
  samples and the command each of those frames caused, against the
  recorded schedule;
- `loop_timing`: what the headless loop needs to be this run's twin: the
  frame -> command latency (image header stamp, the frame's exposure, to the
  arrival of the first command after it; without recorded images from the
  true angle's arrival, which the plant publishes after rendering and
  publishing the frame, so short by those two), the camera's phase (where
  the frames fall within a period relative to t = 0) and the estimator's error
  (the estimate against the
  true angle of the same frame, the nearest in time: its standard
  deviation, robust to outliers, is the twin's measurement noise);
- `headless_twin`: plant_sim's headless loop with the same plant and
  controller parameters (reference_plan.loop_parameters: the nodes' own
  mappings), that latency, that noise, and the camera samples at the run's
  phase, so that a step falls between the same two frames as over DDS. The
  controller takes a new reference from the first frame whose angle reaches
  it after the reference did: the angle arrives about one latency after the
  exposure, so the twin's reference changes that much earlier. Its table is
  measured from the same (recorded) step times.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from actuator_bringup import analysis
from actuator_bringup.at_rest import REST_MAX_S
from actuator_bringup.reference_plan import LoopParameters

#: Rest before the twin's first step [s]: the run's controller has been at reference 0 until
#: at rest (the runner's rule, at_rest), or for at most as long; after this the twin is at
#: rest too, so both start the first step from the same state.
PRE_ROLL_S = REST_MAX_S
#: Seed of the twin's measurement noise.
TWIN_SEED = 1


def recorded_schedule(signals, planned=None, initial_rad: float = 0.0):
    """plant_sim.staircase.Schedule of the recorded reference, t = 0 its first message.

    Each step is the first message of a new value. planned: the Schedule the
    runner published; a level it held (left out) shows no change in the
    record, so that step is placed one planned interval after the one before,
    and the result has one step per planned level. ValueError if the record
    does not show the planned levels.
    """
    from plant_sim.staircase import Schedule
    t, r = signals.get(analysis.ANGLE_REF)
    keep = t >= 0.0
    t, r = t[keep], r[keep]
    if t.size == 0:
        raise ValueError(f'run {signals.name}: no {analysis.ANGLE_REF} message')
    change = np.concatenate(([True], r[1:] != r[:-1]))
    times, levels = [float(x) for x in t[change]], [float(x) for x in r[change]]
    end = max(analysis.run_end(signals), float(t[-1]) + 1e-3)
    if planned is None:
        return Schedule(tuple(times), tuple(levels), float(initial_rad), end)
    out, k, previous = [], -1, None
    for i, level in enumerate(planned.levels_rad):
        if level != previous:
            k += 1
            if k >= len(levels) or levels[k] != level:
                raise ValueError(f'run {signals.name}: recorded reference levels {levels} are '
                                 f'not the planned {list(planned.levels_rad)}')
            out.append(times[k])
        else:
            out.append(out[-1] + planned.step_times_s[i] - planned.step_times_s[i - 1])
        previous = level
    return Schedule(tuple(out), tuple(planned.levels_rad), planned.initial_rad, end)


def commands_of_frames(signals, topic: str, frame_times_s) -> np.ndarray:
    """Return the command each frame caused, at the frames' times [s] (the largest if several).

    A command reaches the recorder a few milliseconds after the frame's true
    angle (or just before it, when the recorder is busy with the frame), a
    period before the next frame's: each command goes to the nearest frame.
    A frame without one (lost) holds the command before it. So a step's peak
    is that of the commands computed during the step, as in the headless
    loop, not the previous level's command still in force at the step.
    """
    t_cmd, values = signals.get(topic)
    out = analysis.held(signals, topic, frame_times_s, before=0.0)
    if t_cmd.size:
        owner = nearest(np.asarray(frame_times_s, dtype=float), t_cmd)
        got = np.full(out.shape, -np.inf)
        np.maximum.at(got, owner, values)
        out = np.where(np.isfinite(got), got, out)
    return out


def run_steps(signals, schedule, max_reachable_rad: float = math.inf) -> list:
    """Return the [StepResult] of a recorded run.

    On the true angle (the estimate on a bench), with the peak of the
    commands its frames caused (commands_of_frames).
    """
    from plant_sim.staircase import step_table
    used = analysis.metric_signals(signals)
    t, y = signals.get(used['angle'])
    t, unique = np.unique(t, return_index=True)
    y = y[unique]
    pressure = (commands_of_frames(signals, used['pressure'], t) if used['pressure']
                else None)
    return step_table(t, y, schedule, pressure, max_reachable_rad=max_reachable_rad)


@dataclass(frozen=True)
class LoopTiming:
    """A run's loop timing and estimator error (SI units; see the module docstring)."""

    latency_s: float          # median frame -> command latency
    latency_p90_s: float
    latency_samples: int
    latency_source: str       # 'image stamps' or 'true-angle arrival'
    period_s: float           # camera period
    phase_s: float            # frames at phase_s + k period_s (t = 0: the first reference)
    noise_std_rad: float      # standard deviation of estimate - true angle
    noise_samples: int

    def describe(self) -> str:
        return (f'frame -> command latency {1e3 * self.latency_s:.1f} ms median '
                f'({1e3 * self.latency_p90_s:.1f} ms p90, {self.latency_samples} frames, from '
                f'{self.latency_source}), estimator error std {self.noise_std_rad:.4f} rad '
                f'({self.noise_samples} frames)')


def nearest(times, at):
    """Index of the element of sorted `times` nearest to each of `at`.

    An estimate and the true angle of the same frame reach the recorder a few
    milliseconds apart, in either order (the recorder may still be busy with
    the frame itself), while frames are a camera period apart.
    """
    right = np.clip(np.searchsorted(times, at), 0, times.size - 1)
    left = np.clip(right - 1, 0, times.size - 1)
    return np.where(np.abs(times[left] - at) <= np.abs(times[right] - at), left, right)


def frame_phase_s(frame_times_s, period_s: float) -> float:
    """Where frames at frame_times_s [s] fall within a period: circular mean, in [0, period)."""
    angles = 2.0 * np.pi * np.asarray(frame_times_s, dtype=float) / period_s
    mean = np.angle(np.mean(np.exp(1j * angles)))
    return float((mean / (2.0 * np.pi) * period_s) % period_s)


def _frames(signals, frame_stamps_s=None):
    """(frame times [s], source) of a run: the image stamps, else the true angles' arrivals."""
    if frame_stamps_s is not None and len(frame_stamps_s):
        frames, source = np.sort(np.asarray(frame_stamps_s, dtype=float)), 'image stamps'
    else:
        frames, source = np.asarray(signals.get(analysis.ANGLE_TRUE)[0], dtype=float), \
            'true-angle arrival'
    if frames.size == 0 or signals.get(analysis.PRESSURE_CMD)[0].size == 0:
        raise ValueError(f'run {signals.name}: no frames or no commands to time')
    return frames, source


def frame_latencies_s(signals, period_s: float, frame_stamps_s=None):
    """Return (frame times [s], their frame -> command latencies [s], source) of a run.

    A frame's latency is the time to the first command after it, kept only when shorter
    than a period (a command of this frame, not a later one). frame_stamps_s: the image
    header stamps [s] since t0 ('image stamps'); without them the true angles' arrival
    times stand in for the frames ('true-angle arrival').
    """
    t_cmd = signals.get(analysis.PRESSURE_CMD)[0]
    frames, source = _frames(signals, frame_stamps_s)
    first_after = np.searchsorted(t_cmd, frames, side='right')
    ok = first_after < t_cmd.size
    latency = t_cmd[first_after[ok]] - frames[ok]
    mine = latency < period_s
    return frames[ok][mine], latency[mine], source


def onset_latencies_s(frames_s, latencies_s, start_s: float, period_s: float,
                      frames_after: int = 2) -> list:
    """Return the latencies [s] of the frames that decide a step's onset, sorted, unique to 1 ms.

    The frames from one period before start_s to frames_after periods after it: the
    commands answering them drive the plant over the samples on which the default loop's
    dead-time meter counts the step's onset (docs/controller.md, section 0.2), and across
    a few milliseconds of their latency that count, and the step's settling with it, can
    jump (docs/experiments.md, the latency cliff). A median over the run does not show
    what those few frames had.
    """
    frames = np.asarray(frames_s, dtype=float)
    inside = (frames >= start_s - period_s) & (frames <= start_s + frames_after * period_s)
    return sorted({round(float(v), 3) for v in np.asarray(latencies_s, dtype=float)[inside]})


def loop_timing(signals, period_s: float, frame_stamps_s=None) -> LoopTiming:
    """Return the run's timing; frame_stamps_s: the image header stamps [s] since t0."""
    t_true, y_true = signals.get(analysis.ANGLE_TRUE)
    frames, _source = _frames(signals, frame_stamps_s)
    _timed, latency, source = frame_latencies_s(signals, period_s, frame_stamps_s)
    t_est, y_est = signals.get(analysis.ANGLE_EST)
    errors = y_est - y_true[nearest(t_true, t_est)] if t_true.size else np.empty(0)
    return LoopTiming(
        float(np.median(latency)) if latency.size else math.nan,
        float(np.percentile(latency, 90)) if latency.size else math.nan,
        int(latency.size), source, float(period_s), frame_phase_s(frames, period_s),
        robust_std(errors), int(errors.size))


def stall_s(times_s, start_s: float, end_s: float, period_s: float = 0.1) -> float:
    """Return how long a recorded stream of this run stood still in [start_s, end_s] [s].

    The sum, over gaps between consecutive messages longer than 1.5 times the stream's
    median gap (over the whole run; period_s with fewer than three messages), of their
    excess over that median: a loaded machine that starves a process of the loop for that
    long delays the loop's settling by as much.
    """
    t = np.sort(np.asarray(times_s, dtype=float))
    usual = float(np.median(np.diff(t))) if t.size > 2 else period_s
    # From the last message at or before start_s: a gap the window starts in counts too
    # (the loop got the step's first frames late, and back to back).
    first = max(int(np.searchsorted(t, start_s, side='right')) - 1, 0)
    gaps = np.diff(t[first:int(np.searchsorted(t, end_s, side='right'))])
    return float(np.sum(gaps[gaps > 1.5 * usual] - usual))


def robust_std(values) -> float:
    """Return 1.4826 x the median absolute deviation of `values`.

    That is the standard deviation of Gaussian values, unmoved by a few outliers (why:
    docs/experiments.md, the twin's estimator error).
    """
    values = np.asarray(values, dtype=float)
    if values.size < 2:
        return 0.0
    return float(1.4826 * np.median(np.abs(values - np.median(values))))


def twin_offset_s(timing: LoopTiming) -> float:
    """Return the offset of the twin's time h on the run's axis t = h - offset [s].

    PRE_ROLL_S at reference 0 before the run's t = 0, less the camera phase, so that the
    twin's samples at k period fall on the run's frames.
    """
    return PRE_ROLL_S - timing.phase_s


def loop_stall_s(signals, start_s: float, end_s: float) -> float:
    """Return the longer stall_s of the run's commands and true angles in [start_s, end_s] [s]."""
    return max(stall_s(signals.get(topic)[0], start_s, end_s)
               for topic in (analysis.PRESSURE_CMD, analysis.ANGLE_TRUE))


def latency_spread_s(timing: LoopTiming, count: int = 9) -> list:
    """Frame -> command latencies spanning the run's own spread, `count` of them, evenly [s].

    From the median less its distance to the 90th percentile (at least 0) to the 90th
    percentile: the twins of these latencies show what the run's latency jitter alone can do
    to the loop (the default loop's first step settles in 0.67 s at a 20 ms latency and
    1.23 s at 25 ms, docs/experiments.md). Only the median if either is unknown.
    """
    median, p90 = timing.latency_s, timing.latency_p90_s
    if not (math.isfinite(median) and math.isfinite(p90)) or count < 2:
        return [0.0 if math.isnan(median) else median]
    spread = max(p90 - median, 0.0)
    return [float(v) for v in np.linspace(max(median - spread, 0.0), median + spread, count)]


def headless_twin(params: LoopParameters, schedule, timing: LoopTiming,
                  max_reachable_rad: float = math.inf, seed: int = TWIN_SEED):
    """(ClosedLoopResult, [StepResult]) of the headless loop standing in for a recorded run.

    The twin's time h maps onto the run's t = h - offset, offset = PRE_ROLL_S -
    phase (its samples at k period fall on the run's frames); the reference
    it applies is schedule(t + latency) (see the module docstring); the
    table is computed on the run's time axis against `schedule`.
    """
    from dataclasses import replace

    from operator_controller import make_controller
    from plant_sim.closed_loop import run_closed_loop
    from plant_sim.dynamics import PlantSimulator
    from plant_sim.staircase import step_table
    period = timing.period_s
    offset = twin_offset_s(timing)
    latency = 0.0 if math.isnan(timing.latency_s) else timing.latency_s
    plant = PlantSimulator(replace(params.plant, noise_std_rad=timing.noise_std_rad, seed=seed))
    controller = make_controller(params.controller.replace(sample_period_s=period))
    samples = int(math.floor((schedule.end_s + offset - 1e-9) / period))
    with warnings.catch_warnings():
        warnings.simplefilter('ignore')   # plant_sim warns once if the true plant saturates
        result = run_closed_loop(plant, controller,
                                 lambda h: schedule.reference_rad(h - offset + latency),
                                 samples * period, period, command_latency_s=latency)
    steps = step_table(result.time_s - offset, result.angle_true_rad, schedule,
                       result.command_pa, max_reachable_rad=max_reachable_rad)
    return result, steps


def sweep(scenario, factors, timing: LoopTiming) -> dict:
    """{E factor: (ReferencePlan, [StepResult])}: the scenario headless with the true E scaled.

    Each factor gets its own plan (a softer or stiffer plant reaches other
    levels) on the planned step times, camera samples on the steps, the
    run's latency and estimator noise.
    """
    from dataclasses import replace

    from actuator_bringup.reference_plan import loop_parameters, plan_reference
    out = {}
    nominal = loop_parameters(scenario).plant.actuator.youngs_modulus_pa
    for factor in factors:
        params = loop_parameters(scenario, youngs_modulus_pa=factor * nominal)
        plan = plan_reference(scenario, params)
        _result, steps = headless_twin(params, plan.schedule, replace(timing, phase_s=0.0),
                                       plan.reach.top_rad)
        out[factor] = (plan, steps)
    return out


def lipschitz_twin(params: LoopParameters, plan, timing: LoopTiming, controller_values: dict):
    """Return the running eq. (15) estimate from the headless twin of a ramp/step run, or None."""
    from actuator_bags.bag_export import Signals
    from plant_sim.staircase import Schedule
    schedule = plan.schedule or Schedule(
        tuple(np.arange(0.0, plan.duration_s, 0.05)),
        tuple(plan.value(t) for t in np.arange(0.0, plan.duration_s, 0.05)), 0.0,
        plan.duration_s)
    result, _steps = headless_twin(params, schedule, timing)
    offset = twin_offset_s(timing)
    keep = result.time_s >= offset
    t = result.time_s[keep] - offset
    series = {analysis.ANGLE_TRUE: (t, result.angle_true_rad[keep]),
              analysis.ANGLE_EST: (t, result.angle_measured_rad[keep]),
              analysis.PRESSURE: (t, result.pressure_pa[keep]),
              analysis.ANGLE_REF: (t, result.reference_rad[keep])}
    return analysis.lipschitz_series(Signals('headless twin', 0, series), controller_values)


def _cell(row, left_out: bool) -> str:
    if left_out:
        return 'left out'
    if row.to_rad == row.from_rad or math.isnan(row.overshoot_fraction):
        return '-'
    if not row.reachable:
        return 'unreachable'
    settle = 'never' if math.isinf(row.settling_time_s) else f'{row.settling_time_s:.2f} s'
    peak = '-' if math.isnan(row.peak_pressure_pa) else f'{row.peak_pressure_pa / 1e3:.1f}'
    return (f'{settle} / {100 * row.overshoot_fraction:.1f} % / '
            f'{row.steady_state_error_rad:.3f} / {peak}')


def format_steps(runs: dict, requested: tuple, left_out: dict | None = None) -> str:
    """Markdown, one row per requested step, one column per case.

    runs: {case: [StepResult]} (one per level, in order); requested: the
    first case's levels as planned (row labels); left_out: {case: indices}.
    A cell whose step differs from the row's (after a level left out) names it.
    """
    left_out = left_out or {}
    names = list(runs)
    lines = ['| step [rad] | ' + ' | '.join(f'{n}: settling / overshoot / sse [rad] / peak [kPa]'
                                           for n in names) + ' |',
             '|---|' + '---|' * len(names)]
    previous = 0.0
    for i, level in enumerate(requested):
        cells = []
        for name in names:
            row = runs[name][i]
            cell = _cell(row, i in left_out.get(name, ()))
            if cell not in ('left out', '-') and (row.from_rad, row.to_rad) != (previous, level):
                cell = f'({row.from_rad:g} -> {row.to_rad:g}) {cell}'
            cells.append(cell)
        lines.append(f'| {previous:g} -> {level:g} | ' + ' | '.join(cells) + ' |')
        previous = level
    return '\n'.join(lines)


def worst_row(steps) -> tuple:
    """(worst settling [s], overshoot, sse [rad], counted steps).

    As plant_sim.staircase.worst_step gives them.
    """
    from plant_sim.staircase import counted_steps, worst_step
    return (*worst_step(steps), len(counted_steps(steps)))


def format_worst(rows) -> str:
    """Markdown of [(case, where, E factor, steps)]: the worst counted step of each."""
    lines = ['| case | run | true E | worst settling | worst overshoot [%] | worst sse [rad] | '
             'steps counted |', '|---|---|---:|---:|---:|---:|---:|']
    for case, where, factor, steps in rows:
        settle, over, sse, count = worst_row(steps)
        settle_text = 'never' if math.isinf(settle) else f'{settle:.2f} s'
        lines.append(f'| {case} | {where} | x{factor:.1f} | {settle_text} | {100 * over:.1f} | '
                     f'{sse:.4f} | {count} |')
    return '\n'.join(lines)


def format_agreement(dds: dict, twins: dict, requested: tuple) -> str:
    """Markdown: settling over DDS against the twin's, per step and case [s]."""
    names = list(dds)
    lines = ['| step [rad] | ' + ' | '.join(f'{n}: DDS / headless [s]' for n in names) + ' |',
             '|---|' + '---|' * len(names)]
    previous = 0.0
    for i, level in enumerate(requested):
        cells = []
        for name in names:
            a, b = dds[name][i], twins[name][i]
            if a.to_rad == a.from_rad or math.isnan(a.settling_time_s):
                cells.append('-')
                continue
            fmt = ('never' if math.isinf(x) else f'{x:.2f}' for x in (a.settling_time_s,
                                                                         b.settling_time_s))
            cells.append(' / '.join(fmt))
        lines.append(f'| {previous:g} -> {level:g} | ' + ' | '.join(cells) + ' |')
        previous = level
    return '\n'.join(lines)


def steps_json(steps) -> list:
    """[StepResult] -> JSON-safe dicts (inf/nan as strings)."""
    from dataclasses import asdict

    def safe(v):
        return v if not isinstance(v, float) or math.isfinite(v) else str(v)
    return [{k: safe(v) for k, v in asdict(s).items()} for s in steps]

