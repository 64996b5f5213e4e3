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

"""The staircase over a set of plants, headless, for any controller mode (no rclpy).

One plant (plant_sim.uncertainty.PlantCase) runs the staircase of
controller_study (0.5, 1, 2, 3, 4, max, 2.5, 0.5 rad) through
plant_sim's headless loop with the set's extra dimensions (angle late by
d samples, command-latency jitter, tube delay, bending). Levels beyond the
plant's reach are clipped to it (plant_sim.staircase.clip_levels):

    top = floor_0.01(min(controller's accepted maximum, true reach at the clamp - 0.05 rad))

where the true reach is the angle the TRUE plant holds at rest at the
controller's pressure clamp; 0.05 rad keeps the controller some authority
below the clamp (so a stiff plant at E x1.4 runs its own staircase up to
what it can hold, and its "max" step is a real, reachable step). Every step
whose level changed counts; a plant passes when every counted step settles
within SETTLE_LIMIT_S with overshoot <= OVERSHOOT_LIMIT (the acceptance).
Before the first step the controller runs PRE_ROLL_S at reference 0, as the
node does over DDS before the staircase starts.
"""

from __future__ import annotations

import math
import statistics
import warnings
from dataclasses import dataclass

from operator_controller import ControllerParameters, make_controller
from plant_sim.closed_loop import DEFAULT_COMMAND_LATENCY_S
from plant_sim.dynamics import PlantSimulator
from plant_sim.staircase import (clip_levels, counted_steps, floor_level_rad, run_staircase,
                                 staircase, true_reachable_max_rad, worst_step)
from plant_sim.uncertainty import PlantCase

#: Acceptance per plant: every counted step within this settling time [s] and overshoot.
SETTLE_LIMIT_S = 1.5
OVERSHOOT_LIMIT = 0.05
#: Distance kept below the plant's own reach at the clamp [rad] (module doc).
REACH_MARGIN_RAD = 0.05
DWELL_S = 3.0
RATE_HZ = 10.0
#: The controller runs this long at reference 0 before the first step [s]: over DDS the
#: node computes from its first angle on with its reference parameter (0 rad) until the
#: staircase starts, so its reference model and prefilter start at rest at 0, not at the
#: first level (a headless run that starts at the first level favours the first step).
PRE_ROLL_S = 1.0


@dataclass(frozen=True)
class PlantRun:
    """One plant's staircase: worst settling [s], worst overshoot, worst sse [rad], steps."""

    case: PlantCase
    settling_s: float
    overshoot: float
    sse_rad: float
    steps: tuple
    top_rad: float

    @property
    def passed(self) -> bool:
        return self.settling_s <= SETTLE_LIMIT_S and self.overshoot <= OVERSHOOT_LIMIT


def schedule_for(params: ControllerParameters, plant: PlantSimulator, dwell_s: float = DWELL_S):
    """The staircase for this controller and plant, levels clipped to the plant's reach."""
    reach = true_reachable_max_rad(plant, params.max_pressure_pa) - REACH_MARGIN_RAD
    top = floor_level_rad(min(params.max_reference_rad, reach))
    return clip_levels(staircase(top, dwell_s, start_s=PRE_ROLL_S), top), top


def run_plant(params: ControllerParameters, case: PlantCase, rate_hz: float = RATE_HZ,
              dwell_s: float = DWELL_S,
              latency_s: float = DEFAULT_COMMAND_LATENCY_S) -> PlantRun:
    """The staircase of one plant with a fresh controller of `params` (module doc)."""
    period = 1.0 / rate_hz
    plant = PlantSimulator(case.plant_parameters())
    schedule, top = schedule_for(params, plant, dwell_s)
    controller = make_controller(params.replace(sample_period_s=period))
    with warnings.catch_warnings():
        warnings.simplefilter('ignore')  # plant_sim warns once if the true plant saturates
        _result, steps = run_staircase(plant, controller, schedule, period, latency_s,
                                       params.max_pressure_pa, late_samples=case.loop_late_samples,
                                       jitter_s=case.jitter_s, jitter_seed=case.seed + 7)
    settle, over, sse = worst_step(steps)
    return PlantRun(case, settle, over, sse, tuple(counted_steps(steps)), top)


def run_set(params: ControllerParameters, cases, **kwargs) -> list:
    """[PlantRun] of every case."""
    return [run_plant(params, case, **kwargs) for case in cases]


@dataclass(frozen=True)
class SetSummary:
    """Figures of a set: passed fraction, median / worst of the per-plant worst steps."""

    plants: int
    passed: int
    median_settling_s: float
    worst_settling_s: float
    median_overshoot: float
    worst_overshoot: float

    @property
    def fraction(self) -> float:
        return self.passed / self.plants if self.plants else math.nan


def summarise(runs) -> SetSummary:
    """SetSummary of [PlantRun] (an unsettled step counts as inf settling)."""
    settle = [r.settling_s for r in runs]
    over = [r.overshoot for r in runs]
    return SetSummary(len(runs), sum(r.passed for r in runs), statistics.median(settle),
                      max(settle), statistics.median(over), max(over))


def tuning_score(runs) -> tuple:
    """The one tuning rule's key (smaller is better): fewest failed plants, then the
    median worst settling, then the worst overshoot (docs/controller.md).
    """
    s = summarise(runs)
    return (s.plants - s.passed, s.median_settling_s, s.worst_overshoot)
