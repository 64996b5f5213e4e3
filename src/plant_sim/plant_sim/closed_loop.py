"""Headless closed loop: plant + sampled angle measurement + any controller, no ROS.

At each camera sample k (t_k = k * camera_period_s, k = 0 .. K-1) the runner
1. measures the angle (plant.measure_angle_rad(): true angle + seeded noise),
2. evaluates the reference r(t_k),
3. calls controller.update(measured, r) -> pressure command [Pa],
4. applies that command (plant.set_command: clamped, NaN ignored) and
   advances the plant by one camera period.

So the command computed from the frame at t_k acts during [t_k, t_k+1): one
sample of delay like a camera feeding a controller. Row k of the result holds
the values at t_k (measurement, reference, command computed then, and the
chamber pressure at t_k). The controller protocol is duck typed:
`reset()` and `update(angle_rad, reference_rad) -> pressure_pa`.
"""

import math
from dataclasses import dataclass
from typing import Callable, Union

import numpy as np

from .dynamics import PlantSimulator


@dataclass(frozen=True)
class ClosedLoopResult:
    """One row per camera sample; arrays of equal length (SI units)."""

    time_s: np.ndarray
    angle_true_rad: np.ndarray
    angle_measured_rad: np.ndarray
    reference_rad: np.ndarray
    command_pa: np.ndarray
    pressure_pa: np.ndarray


def run_closed_loop(plant: PlantSimulator, controller,
                    reference_rad: Union[float, Callable[[float], float]],
                    duration_s: float, camera_period_s: float = 0.1,
                    reset: bool = True) -> ClosedLoopResult:
    """Run plant and controller for duration_s [s] sampled every camera_period_s [s].

    reference_rad is a constant [rad] or a callable t_s -> rad (t = 0 is the
    start of the run, the step time of a step reference). With reset=True the
    plant and the controller are reset first. The number of samples is
    round(duration_s / camera_period_s) + 1 (the last one at duration_s).
    The command stored in row k is what the controller returned (before the
    plant clamps it); pressure_pa is the chamber pressure at t_k.
    """
    if not (math.isfinite(camera_period_s) and camera_period_s > 0):
        raise ValueError(f'camera_period_s must be > 0, got {camera_period_s!r}')
    if not (math.isfinite(duration_s) and duration_s >= 0):
        raise ValueError(f'duration_s must be >= 0, got {duration_s!r}')
    step_s = plant.params.internal_step_s
    if abs(camera_period_s / step_s - round(camera_period_s / step_s)) > 1e-6:
        raise ValueError(f'camera_period_s ({camera_period_s!r}) must be a multiple of the '
                         f"plant's internal step ({step_s!r} s)")
    reference = reference_rad if callable(reference_rad) else (
        lambda _t, value=float(reference_rad): value)
    if reset:
        plant.reset()
        controller.reset()
    count = int(round(duration_s / camera_period_s)) + 1
    start_s = plant.time_s
    rows = np.empty((count, 6))
    for k in range(count):
        t = k * camera_period_s
        measured = plant.measure_angle_rad()
        ref = float(reference(t))
        command = float(controller.update(measured, ref))
        rows[k] = (t, plant.angle_rad, measured, ref, command, plant.pressure_pa)
        plant.set_command(command)
        if k < count - 1:
            # Advance to an absolute time so rounding never accumulates.
            plant.advance(start_s + (k + 1) * camera_period_s - plant.time_s)
    return ClosedLoopResult(*(rows[:, i].copy() for i in range(6)))
