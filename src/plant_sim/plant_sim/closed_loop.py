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

"""Headless closed loop: plant + sampled angle measurement + any controller, no ROS.

At each camera sample k (t_k = k * camera_period_s, k = 0 .. K-1) the runner
1. measures the angle (plant.measure_angle_rad(): true angle + seeded noise),
2. evaluates the reference r(t_k),
3. calls controller.update(measured, r) -> pressure command [Pa],
4. applies that command (plant.set_command: clamped, NaN ignored) at
   t_k + command_latency_s, and advances the plant.

So the command computed from the frame at t_k acts during
[t_k + L, t_k+1 + L): one sample of delay like a camera feeding a
controller, plus the latency L from the frame's exposure to the command
reaching the regulator. Over DDS L is the frame -> command latency that
`benchmarks/bench_bringup.py` measures (frame stamp to the pressure command
it causes). DEFAULT_COMMAND_LATENCY_S is that latency's median at a 10 Hz
camera rounded to the plant's 1 ms step (the figure: docs/controller.md),
so that headless figures are those of the current transport; pass 0.0 for
the ideal loop of the paper's Simulink model.

Row k of the result holds the values at t_k (measurement, reference, command
computed then, the chamber pressure at t_k, and the true contact force of
an object at t_k, 0 without one: plant_sim.contact). The controller protocol is
duck typed: `reset()` and `update(angle_rad, reference_rad) -> pressure_pa`.
"""

import math
from dataclasses import dataclass
from typing import Callable, Optional, Union

import numpy as np

from .dynamics import PlantSimulator

#: Frame -> command latency [s] applied by default (see the module docstring).
DEFAULT_COMMAND_LATENCY_S = 0.009


@dataclass(frozen=True)
class ClosedLoopResult:
    """One row per camera sample; arrays of equal length (SI units)."""

    time_s: np.ndarray
    angle_true_rad: np.ndarray
    angle_measured_rad: np.ndarray
    reference_rad: np.ndarray
    command_pa: np.ndarray
    pressure_pa: np.ndarray
    grip_force_true_n: Optional[np.ndarray] = None


def run_closed_loop(plant: PlantSimulator, controller,
                    reference_rad: Union[float, Callable[[float], float]],
                    duration_s: float, camera_period_s: float = 0.1,
                    reset: bool = True,
                    command_latency_s: float = DEFAULT_COMMAND_LATENCY_S,
                    late_samples: int = 1, jitter_s: float = 0.0,
                    jitter_seed: int = 0) -> ClosedLoopResult:
    """Run plant and controller for duration_s [s] sampled every camera_period_s [s].

    reference_rad is a constant [rad] or a callable t_s -> rad (t = 0 is the
    start of the run, the step time of a step reference). With reset=True the
    plant and the controller are reset first. The number of samples is
    round(duration_s / camera_period_s) + 1 (the last one at duration_s).
    Sample instants t_k = k camera_period_s and the latency are rounded to the
    plant's internal step (1 ms by default), so any rate works (30 Hz samples
    lie at most half a step off their ideal times; time_s holds the rounded
    ones). The command computed at t_k reaches the plant at
    t_k + command_latency_s [s] (>= 0, any size: commands still in flight at
    the end of the run are dropped). The command stored
    in row k is what the controller returned (before the plant clamps it);
    pressure_pa is the chamber pressure at t_k.

    late_samples d >= 1: the controller at t_k gets the measurement taken at
    t_{k-d+1} (d = 1: the newest frame, the loop above; the first d - 1
    samples repeat the first measurement, the plant being at rest). jitter_s
    >= 0: each command's latency is command_latency_s plus a uniform draw in
    [0, jitter_s] (generator seeded with jitter_seed); commands reach the plant
    in the order of their arrival. angle_measured_rad holds what the
    controller was given.
    """
    if not (math.isfinite(camera_period_s) and camera_period_s > 0):
        raise ValueError(f'camera_period_s must be > 0, got {camera_period_s!r}')
    if not (math.isfinite(duration_s) and duration_s >= 0):
        raise ValueError(f'duration_s must be >= 0, got {duration_s!r}')
    if not (math.isfinite(command_latency_s) and command_latency_s >= 0):
        raise ValueError(f'command_latency_s must be finite and >= 0, got {command_latency_s!r}')
    if isinstance(late_samples, bool) or int(late_samples) != late_samples or late_samples < 1:
        raise ValueError(f'late_samples must be an integer >= 1, got {late_samples!r}')
    if not (math.isfinite(jitter_s) and jitter_s >= 0):
        raise ValueError(f'jitter_s must be finite and >= 0, got {jitter_s!r}')
    step_s = plant.params.internal_step_s
    jitter_rng = np.random.default_rng(int(jitter_seed)) if jitter_s > 0 else None
    measurements = []
    reference = reference_rad if callable(reference_rad) else (
        lambda _t, value=float(reference_rad): value)
    if reset:
        plant.reset()
        controller.reset()
    count = int(round(duration_s / camera_period_s)) + 1
    start_steps = int(round(plant.time_s / step_s))
    # Sample instants and latency on the plant's step grid (at most half a step off).
    sample_steps = [int(round(k * camera_period_s / step_s)) for k in range(count)]
    latency_steps = int(round(command_latency_s / step_s))
    pending = []  # (step at which the command reaches the plant, command), in order
    rows = np.empty((count, 7))

    def advance_to(target_steps):
        # Apply every command due before target_steps at its own time, then go on.
        while pending and pending[0][0] <= target_steps:
            due, command = pending.pop(0)
            _advance_steps(plant, start_steps + due, step_s)
            plant.set_command(command)
        _advance_steps(plant, start_steps + target_steps, step_s)

    for k in range(count):
        t = sample_steps[k] * step_s
        measurements.append(plant.measure_angle_rad())
        measured = measurements[max(k - int(late_samples) + 1, 0)]
        ref = float(reference(t))
        command = float(controller.update(measured, ref))
        rows[k] = (t, plant.angle_rad, measured, ref, command, plant.pressure_pa,
                   plant.grip_force_n)
        due = sample_steps[k] + latency_steps
        if jitter_rng is not None:
            due += int(round(jitter_rng.uniform(0.0, jitter_s) / step_s))
        pending.append((due, command))
        pending.sort(key=lambda item: item[0])
        advance_to(sample_steps[k])  # applies it now if the latency is 0
        if k < count - 1:
            # Advance to an absolute step count so rounding never accumulates.
            advance_to(sample_steps[k + 1] - 1)
            _advance_steps(plant, start_steps + sample_steps[k + 1], step_s)
    return ClosedLoopResult(*(rows[:, i].copy() for i in range(7)))


def _advance_steps(plant: PlantSimulator, target_steps: int, step_s: float) -> None:
    steps = target_steps - int(round(plant.time_s / step_s))
    if steps > 0:
        plant.advance(steps * step_s)
