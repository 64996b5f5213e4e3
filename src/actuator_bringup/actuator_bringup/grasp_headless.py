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

"""Headless grasp scenario: close on an object, a staircase of force set points, release.

No ROS: the simulated plant (plant_sim, with an object), the grasp controller
(operator_controller.grasp on the shipped angle controller and the grip force
estimator) and a 10 Hz sampled loop with the frame -> command latency of
plant_sim.closed_loop. The true contact force is recorded at the plant's 1 ms
step (overshoot and settling are measured on it, not on 10 Hz samples).

Metrics (docs/grip.md, "Grasp: measured"):
- contact_delay_s: first 1 ms sample with a true force > 0 (touch) to the
  first camera sample at which the estimator reports contact.
- per force step i (set point F_i from t_i, or from the contact for the
  first one): settling_time_s, the first time after which the true force
  stays within +-5 % of F_i until the step's end; overshoot_fraction, the
  largest excursion past F_i in the step's direction over |F_i - F_{i-1}|
  (F_{-1} = 0 at the contact); estimate_error_fraction, |F^ - F| / F at the
  last camera sample of the step.
- peak_command_pa, and whether any command exceeded the force limit's pressure.

`python -m actuator_bringup.grasp_headless` prints the table of the cases below.
"""

import argparse
import math
from dataclasses import dataclass, field
from typing import List, NamedTuple, Optional, Sequence, Tuple

import numpy as np

from actuator_model import TABLE1
from actuator_model.grip import head_on_disc
from actuator_model.rig import NOMINAL_DEAD_ZONE_PA
from operator_controller.controller import make_controller
from operator_controller.grasp import GRIP, GraspController, GraspParameters
from operator_controller.grip_estimator import GripForceEstimator
from operator_controller.parameters import ControllerParameters
from plant_sim.closed_loop import DEFAULT_COMMAND_LATENCY_S
from plant_sim.dynamics import PlantParameters, PlantSimulator

#: Force set points [N] of the staircase and the seconds each is held.
FORCE_STEPS_N = (0.2e-3, 0.4e-3, 0.6e-3, 0.3e-3)
HOLD_S = 2.0
SETTLING_BAND = 0.05


@dataclass(frozen=True)
class GraspCase:
    """One object and one plant (SI units)."""

    name: str
    contact_angle_rad: float = 2.0
    radius_m: float = 1e-3
    stiffness_n_per_m: float = math.inf
    youngs_ratio: float = 1.0
    dead_zone_pa: float = NOMINAL_DEAD_ZONE_PA
    angle_noise_std_rad: float = 0.005
    approach_target_rad: Optional[float] = None   # default: contact angle + 1 rad
    force_steps_n: Tuple[float, ...] = FORCE_STEPS_N
    hold_s: float = HOLD_S
    approach_s: float = 6.0
    release_s: float = 3.0
    camera_period_s: float = 0.1
    remove_object_at_s: Optional[float] = None
    seed: int = 1


class StepFigures(NamedTuple):
    set_point_n: float
    settling_time_s: float
    overshoot_fraction: float
    estimate_error_fraction: float


@dataclass
class GraspRun:
    """Samples of one run: camera rows and the 1 ms true force."""

    case: GraspCase
    time_s: np.ndarray = None
    angle_rad: np.ndarray = None
    pressure_pa: np.ndarray = None
    command_pa: np.ndarray = None
    force_ref_n: np.ndarray = None
    force_estimate_n: np.ndarray = None
    contact: np.ndarray = None
    state: List[str] = field(default_factory=list)
    fine_time_s: np.ndarray = None
    fine_force_n: np.ndarray = None
    events: list = field(default_factory=list)
    step_times_s: Tuple[float, ...] = ()
    force_cap_exceeded: bool = False


def _schedule(case: GraspCase):
    start = case.approach_s
    times = tuple(start + i * case.hold_s for i in range(len(case.force_steps_n)))
    release = start + len(case.force_steps_n) * case.hold_s
    return times, release, release + case.release_s


def run_grasp(case: GraspCase, grasp_params: GraspParameters = GraspParameters()) -> GraspRun:
    """Close on the case's object, hold the force staircase, release (module docstring)."""
    actuator = TABLE1.replace(youngs_modulus_pa=TABLE1.youngs_modulus_pa * case.youngs_ratio,
                              dead_zone_pa=case.dead_zone_pa)
    obj = head_on_disc(case.contact_angle_rad, case.radius_m, actuator.length_m,
                       case.stiffness_n_per_m)
    plant = PlantSimulator(PlantParameters(actuator=actuator, grip_object=obj,
                                           noise_std_rad=case.angle_noise_std_rad,
                                           seed=case.seed))
    angle_controller = make_controller(ControllerParameters(sample_period_s=case.camera_period_s))
    grasp = GraspController(angle_controller, GripForceEstimator(), grasp_params)
    step_times, release_s, end_s = _schedule(case)
    target = (case.contact_angle_rad + 1.0 if case.approach_target_rad is None
              else case.approach_target_rad)
    dt, step = case.camera_period_s, plant.params.internal_step_s
    latency_steps = int(round(DEFAULT_COMMAND_LATENCY_S / step))
    period_steps = int(round(dt / step))
    rows, fine_t, fine_f = [], [], []
    run = GraspRun(case, step_times_s=step_times)
    grasp.grasp(True)
    for k in range(int(round(end_s / dt))):
        t = k * dt
        if case.remove_object_at_s is not None and t >= case.remove_object_at_s \
                and plant.params.grip_object is not None:
            plant.retune(plant.params.replace(grip_object=None))
        index = int(np.searchsorted(step_times, t, side='right')) - 1
        grasp.set_force_ref(case.force_steps_n[max(index, 0)])
        if t >= release_s:
            grasp.grasp(False)
        angle, pressure = plant.measure_angle_rad(), plant.pressure_pa
        command = grasp.update(angle, pressure, target if t < release_s else 0.0, dt)
        cap = grasp.pressure_for_force_pa(angle, grasp_params.force_limit_n)
        run.force_cap_exceeded |= command > cap + 1e-9
        e = grasp.estimator.last
        rows.append((t, plant.angle_rad, pressure, command, grasp.force_command_n, e.force_n,
                     e.contact))
        run.state.append(grasp.state)
        for n in range(period_steps):
            if n == latency_steps:
                plant.set_command(command)
            plant.advance(step)
            fine_t.append(t + (n + 1) * step)
            fine_f.append(plant.grip_force_n)
    data = np.array(rows)
    (run.time_s, run.angle_rad, run.pressure_pa, run.command_pa, run.force_ref_n,
     run.force_estimate_n) = (data[:, i] for i in range(6))
    run.contact = data[:, 6] > 0.5
    run.fine_time_s, run.fine_force_n = np.array(fine_t), np.array(fine_f)
    run.events = list(grasp.events)
    return run


def contact_delay_s(run: GraspRun) -> float:
    """Touch (first true force > 0, 1 ms) to the first sample reporting contact [s]."""
    touched = run.fine_time_s[run.fine_force_n > 0.0]
    detected = run.time_s[run.contact]
    if not touched.size or not detected.size:
        return math.nan
    return float(detected[0] - touched[0])


def step_figures(run: GraspRun) -> List[StepFigures]:
    """Settling, overshoot and estimate error of every force step (module docstring)."""
    grip_rows = np.flatnonzero(np.array(run.state) == GRIP)
    if not grip_rows.size:
        return []
    grip_start = run.time_s[grip_rows[0]]
    out = []
    steps = run.case.force_steps_n
    ends = (*run.step_times_s[1:], run.step_times_s[-1] + run.case.hold_s)
    for i, (start, end, target) in enumerate(zip(run.step_times_s, ends, steps)):
        start = max(start, grip_start) if i == 0 else start
        previous = 0.0 if i == 0 else steps[i - 1]
        inside = (run.fine_time_s > start) & (run.fine_time_s <= end)
        t, f = run.fine_time_s[inside] - start, run.fine_force_n[inside]
        outside = np.abs(f - target) > SETTLING_BAND * target
        settle = 0.0 if not outside.any() else (
            math.inf if outside[-1] else float(t[np.flatnonzero(outside)[-1] + 1]))
        sign = 1.0 if target >= previous else -1.0
        overshoot = max(0.0, float(np.max(sign * (f - target)))) / abs(target - previous)
        last = np.flatnonzero((run.time_s >= start) & (run.time_s < end))[-1]
        true_at = float(np.interp(run.time_s[last], run.fine_time_s, run.fine_force_n))
        error = abs(run.force_estimate_n[last] - true_at) / true_at
        out.append(StepFigures(target, settle, overshoot, error))
    return out


def released(run: GraspRun) -> bool:
    """Tell whether the run ends in angle tracking near the release angle, without force."""
    return run.state[-1] == 'track' and run.fine_force_n[-1] == 0.0 and run.angle_rad[-1] < 0.3


#: The cases of docs/grip.md: rigid to soft, three contact angles, E and dead zone off.
CASES = (
    GraspCase('rigid, 2 rad'),
    GraspCase('rigid, 1.37 rad', contact_angle_rad=1.37),
    GraspCase('rigid, 2.83 rad, r 0.6 mm', contact_angle_rad=2.83, radius_m=0.6e-3,
              force_steps_n=tuple(f / 2.0 for f in FORCE_STEPS_N)),
    GraspCase('soft 300 N/m, 2 rad', stiffness_n_per_m=300.0),
    GraspCase('soft 10 N/m, 2 rad', stiffness_n_per_m=10.0),
    GraspCase('soft 2 N/m, 2 rad', stiffness_n_per_m=2.0),
    GraspCase('soft 2 N/m, 1.37 rad', contact_angle_rad=1.37, stiffness_n_per_m=2.0),
    GraspCase('rigid, 2 rad, E x0.8, p_dead -1 kPa', youngs_ratio=0.8, dead_zone_pa=1000.0),
    GraspCase('rigid, 2 rad, E x1.2, p_dead +1 kPa', youngs_ratio=1.2, dead_zone_pa=3000.0,
              force_steps_n=tuple(f / 2.0 for f in FORCE_STEPS_N)),
    # Set points within what the plant can exert at the rated pressure limit (15.9 kPa,
    # actuator_model.limits): a contact at 2.83 rad, or a plant 20 % stiffer with a larger
    # dead zone, reaches less than the 0.6 mN of the full ladder (docs/grip.md).
    GraspCase('soft 10 N/m, 2.83 rad, E x1.2, p_dead -1 kPa', contact_angle_rad=2.83,
              stiffness_n_per_m=10.0, youngs_ratio=1.2, dead_zone_pa=1000.0,
              force_steps_n=tuple(f / 3.0 for f in FORCE_STEPS_N)),
    GraspCase('soft 2 N/m, 1.37 rad, E x0.8, p_dead +1 kPa', contact_angle_rad=1.37,
              stiffness_n_per_m=2.0, youngs_ratio=0.8, dead_zone_pa=3000.0),
)


def format_table(runs: Sequence[GraspRun]) -> str:
    lines = ['| case | contact delay [s] | worst settling ±5 % [s] | worst overshoot [% of step] '
             '| worst estimate error [%] | peak command [kPa] | force cap kept | released |',
             '|---|---:|---:|---:|---:|---:|---|---|']
    for run in runs:
        figures = step_figures(run)
        settle = max((f.settling_time_s for f in figures), default=math.nan)
        over = max((f.overshoot_fraction for f in figures), default=math.nan)
        error = max((f.estimate_error_fraction for f in figures), default=math.nan)
        lines.append(f'| {run.case.name} | {contact_delay_s(run):.2f} | {settle:.2f} | '
                     f'{100 * over:.1f} | {100 * error:.1f} | {run.command_pa.max() / 1e3:.2f} | '
                     f'{"yes" if not run.force_cap_exceeded else "NO"} | '
                     f'{"yes" if released(run) else "NO"} |')
    return '\n'.join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--case', action='append', help='only the cases whose name contains this')
    args = parser.parse_args(argv)
    cases = [c for c in CASES if not args.case or any(s in c.name for s in args.case)]
    print(format_table([run_grasp(case) for case in cases]))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
