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
Before the first step the controller runs PRE_ROLL_S at reference 0, as it
does over DDS: the runner holds reference 0 until the loop's commands stand
still, for at most at_rest.REST_MAX_S, and the headless twin of a recorded run
rests that long too (staircase_analysis). Until 2026-12-21 this pre-roll was
1 s, shorter than the rest a plant bent at reference 0 gets over DDS.

oracle_run is a study, not a controller: the default loop with its feed-forward
F set to the plant's TRUE static line (the simulator's constants, which no
controller may copy), with or without the feedback, to show how much of a
plant's failure is F's error and how much the feedback's, and with the
feedback's integral held while the reference model is in transit
(integral_gate_pa), with the true F or the loop's own (docs/controller.md,
section 0.7).

The oracle studies are of the loop before its model bank (model_bank False): they
show what the bank had to provide (section 0.7).
"""

from __future__ import annotations

import math
import statistics
import warnings
from dataclasses import dataclass

from actuator_bringup.at_rest import REST_MAX_S
from operator_controller import ControllerParameters, make_controller
from operator_controller.operator_loop import OperatorLoopController
from operator_controller.tracking import PITracker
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
PRE_ROLL_S = REST_MAX_S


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
    """Return the staircase for this controller and plant, levels clipped to the plant's reach."""
    reach = true_reachable_max_rad(plant, params.max_pressure_pa) - REACH_MARGIN_RAD
    top = floor_level_rad(min(params.max_reference_rad, reach))
    return clip_levels(staircase(top, dwell_s, start_s=PRE_ROLL_S), top), top


def run_plant(params: ControllerParameters, case: PlantCase, rate_hz: float = RATE_HZ,
              dwell_s: float = DWELL_S,
              latency_s: float = DEFAULT_COMMAND_LATENCY_S) -> PlantRun:
    """Run the staircase of one plant with a fresh controller of `params` (module doc)."""
    period = 1.0 / rate_hz
    return _staircase_run(params, case, make_controller(params.replace(sample_period_s=period)),
                          period, dwell_s, latency_s)


def _staircase_run(params: ControllerParameters, case: PlantCase, controller, period: float,
                   dwell_s: float, latency_s: float) -> PlantRun:
    """PlantRun of `controller` on the staircase of `case` (levels clipped to its reach)."""
    plant = PlantSimulator(case.plant_parameters())
    schedule, top = schedule_for(params, plant, dwell_s)
    with warnings.catch_warnings():
        warnings.simplefilter('ignore')  # plant_sim warns once if the true plant saturates
        _result, steps = run_staircase(plant, controller, schedule, period, latency_s,
                                       params.max_pressure_pa, late_samples=case.loop_late_samples,
                                       jitter_s=case.jitter_s, jitter_seed=case.seed + 7)
    settle, over, sse = worst_step(steps)
    return PlantRun(case, settle, over, sse, tuple(counted_steps(steps)), top)


class _GatedTracker(PITracker):
    """PITracker whose integral adds nothing while `held` (oracle_run's integral gate)."""

    held = False

    def increment(self, error: float) -> float:
        return 0.0 if self.held else super().increment(error)


class _OracleLoop(OperatorLoopController):
    """The default loop whose F is a given static line s = g Z + b [Pa] (oracle_run).

    line None keeps the loop's own F (prior, calibrated at rest). integral_gate_pa: the
    integral holds on every sample after one where M's output was more than that far from
    its newest input [Pa] (the reference model's transient still in transit).
    """

    def __init__(self, params: ControllerParameters, line, integral_gate_pa=None):
        super().__init__(params)
        self._line = None if line is None else (float(line[0]), float(line[1]))
        self._gate_pa = integral_gate_pa
        self._in_transit = False
        t = self.tracker
        self.tracker = _GatedTracker(t.kp, t.ki_per_s, t.period_s)

    def base_pa(self, z_r: float) -> float:
        if self._line is None:
            return super().base_pa(z_r)
        return self._line[0] * float(z_r) + self._line[1]

    def expected_pa(self, z_r: float) -> float:
        out = super().expected_pa(z_r)
        newest = self._model_queue[-1] if self._model_queue else z_r
        self._in_transit = self._gate_pa is not None and abs(newest - out) > self._gate_pa
        return out

    def update(self, angle_rad: float, reference_rad: float, dt_s: float = None) -> float:
        self.tracker.held = self._in_transit
        return super().update(angle_rad, reference_rad, dt_s)


def true_line(case: PlantCase, p_dead_pa: float) -> tuple:
    """Return the plant's true (g, b [Pa]) of s = g Z(y) + b, for a model dead zone p_dead_pa.

    The plant holds y where u - p_dead,true = E_true / E_nominal x Z(y) (eq. 10 with E
    scaled, docs/controller.md section 0.1), and s = u - p_dead_pa.
    """
    return float(case.e_factor), float(case.dead_zone_pa) - float(p_dead_pa)


def oracle_run(params: ControllerParameters, case: PlantCase, feedback: bool = True,
               gain_error: float = 0.0, rate_hz: float = RATE_HZ,
               dwell_s: float = DWELL_S, integral_gate_pa: float = None,
               true_feedforward: bool = True) -> PlantRun:
    """Run the staircase with F = the plant's true line, its slope x (1 + gain_error).

    feedback False: kp = ki = 0 and no scheduling, so the command is F of the
    prefiltered reference alone. The calibration of F is off (rest_samples 0).
    integral_gate_pa: the integral holds while M's transient is in transit (_OracleLoop).
    true_feedforward False: the loop's own F instead (prior, calibrated at rest as in
    the loop without its model bank), so that the gate can be seen with the F a
    controller had. The model bank is off in every oracle run (module doc).
    """
    period = 1.0 / rate_hz
    p = params.replace(sample_period_s=period, model_bank=False)
    if true_feedforward:
        p = p.replace(rest_samples=0)
    if not feedback:
        p = p.replace(tracking_kp=0.0, tracking_ki=0.0, dead_time_scheduling=False)
    g, b = true_line(case, p.actuator.dead_zone_pa)
    line = (g * (1.0 + gain_error), b) if true_feedforward else None
    return _staircase_run(params, case, _OracleLoop(p, line, integral_gate_pa), period,
                          dwell_s, DEFAULT_COMMAND_LATENCY_S)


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
    """Return the one tuning rule's key (smaller is better).

    Fewest failed plants, then the median worst settling, then the worst overshoot
    (docs/controller.md).
    """
    s = summarise(runs)
    return (s.plants - s.passed, s.median_settling_s, s.worst_overshoot)


def scheduled_margins(params: ControllerParameters, latency_s: float = 0.009,
                      jitter_s: float = 0.015) -> list:
    """Return [(plant, extra late d, E factor, onset n, worst spectral radius)], scheduled loop.

    plant 'set': every corner of the declared set (lag, tube delay, bending omega_n
    and zeta at their bounds; d over its range; E at its bounds and nominal);
    plant 'rig': the project's rig (nominal dynamics, d = 0) at E x0.8/1.0/1.2.
    Each is scheduled by operator_loop.scheduled_design on the earliest onset n it
    can show (stability.fastest_onset_samples with the latency and no jitter), before
    and after the slope scaling (the calibrated slope = E, clipped to the
    feed-forward's bounds); its PI loop (stability.pi_loop_matrix, loop gain 1 / E)
    is evaluated with the latency plus the jitter. Per row the worst radius over
    the corners that give that n.
    """
    import itertools
    from operator_controller.operator_loop import scheduled_design
    from operator_controller.stability import (LagModel, fastest_onset_samples,
                                               pi_loop_spectral_radius)
    from plant_sim import uncertainty as u
    rig = u.nominal()
    plants = [('set', late, e, LagModel(*corner))
              for late in range(u.LATE_SAMPLES_RANGE[0], u.LATE_SAMPLES_RANGE[1] + 1)
              for e in (u.E_FACTOR_RANGE[0], 1.0, u.E_FACTOR_RANGE[1])
              for corner in itertools.product(u.REGULATOR_LAG_RANGE_S, u.TUBE_DELAY_RANGE_S,
                                              u.NATURAL_FREQUENCY_RANGE_RAD_S, u.DAMPING_RANGE)]
    plants += [('rig', 0, e, LagModel(rig.regulator_time_constant_s, rig.tube_delay_s,
                                      rig.natural_frequency_rad_s, rig.damping_ratio))
               for e in (0.8, 1.0, 1.2)]
    worst = {}
    for name, late, e, lag in plants:
        slope = min(max(e, params.feedforward_gain), params.feedforward_max_gain)
        n = fastest_onset_samples(lag, params.sample_period_s, latency_s, late,
                                  params.onset_fraction)
        for scaled in (None, slope):
            kp, ki, _ = scheduled_design(params, n, scaled)
            rho = pi_loop_spectral_radius(kp, ki, params.sample_period_s, 1.0 / e, lag,
                                          latency_s + jitter_s, late)
            key = (name, late, e, n)
            worst[key] = max(worst.get(key, 0.0), rho)
    return [key + (rho,) for key, rho in sorted(worst.items())]
