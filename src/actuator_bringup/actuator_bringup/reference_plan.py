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

"""What reference a run publishes, and the highest level it may publish (no rclpy).

The runner knows both sides of a simulated run: the TRUE plant (plant_sim's
plant.yaml plus the scenario's plant section) and the controller (its config
file plus the scenario's overrides). `loop_parameters` turns both into the
packages' dataclasses with their own pure mappings
(plant_sim.parameters.build_parameters, operator_controller.node_parameters.
build_parameters: one rule, the nodes'), so the reach computed here is the
reach of the processes that run.

`reach` names the limits in force:
- the pressure: min(the controller's clamp, the plant's largest setpoint =
  min(regulator maximum, safety cap));
- the true plant's reach: its static law at that pressure, less
  REACH_MARGIN_RAD (a level closer to the limit leaves the loop no authority;
  plant_sim.staircase counts such levels unreachable with the same margin);
- the controller's reach: the angle its own design model gives at its clamp
  (`ControllerParameters.max_reference_rad`); it refuses references above.
The reachable maximum is the smaller, rounded down to RESOLUTION_RAD.

`plan_reference(scenario)` is what the runner publishes (`value(t)`, with
t = 0 the first reference message): never a level above the reachable
maximum. A staircase level above it is left out (the previous level is held
for that dwell, so every case keeps the same timing); a step or ramp target
above it is refused with a reason that gives the maximum.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from actuator_bringup.scenario import ScenarioError, controller_values, plant_values

#: Levels are rounded down to this [rad] (the staircase's "max" level).
RESOLUTION_RAD = 0.01
#: A level must lie this far below what the true plant holds at the pressure limit [rad].
REACH_MARGIN_RAD = 0.02
#: A ramp is published as a new value this often [s].
RAMP_PUBLISH_S = 0.05


@dataclass(frozen=True)
class LoopParameters:
    """The true plant, the controller and the camera rate of a scenario (SI units)."""

    plant: object            # plant_sim.dynamics.PlantParameters
    controller: object       # operator_controller.ControllerParameters
    camera_rate_hz: float


def loop_parameters(scenario, **plant_changes) -> LoopParameters:
    """Build the dataclasses the scenario's processes build from their parameters.

    plant_changes: plant parameters on top of the scenario's (e.g.
    youngs_modulus_pa for a sweep). The controller's sample period is the
    camera's, as the runner passes it (graphs.node_commands). ScenarioError
    if a value is invalid (the message of the package's own check).
    """
    from operator_controller.node_parameters import build_parameters as controller_parameters
    from plant_sim.parameters import build_parameters as plant_parameters
    from plant_sim.parameters import node_settings
    values = {**plant_values(scenario), **plant_changes}
    try:
        plant, _camera = plant_parameters(values)
        rate = node_settings(values).camera_rate_hz
        # Files in the order the runner passes them (graphs.node_commands): the shipped
        # config, then the camera period, then the scenario's own overrides.
        controller = controller_parameters({**controller_values(scenario.replace(controller={})),
                                            'sample_period_s': 1.0 / rate,
                                            **scenario.controller})
    except (ValueError, OSError) as exc:
        raise ScenarioError(f'scenario {scenario.name}: {exc}') from exc
    return LoopParameters(plant, controller, rate)


def describe_actuator(actuator, static_model: str = 'bellows', relative_to=None) -> str:
    """'eq. (10), E 1.152 MPa (x1.2 of the model's), p_dead 2 kPa' (SI in, text out)."""
    law = 'eq. (10)' if static_model == 'bellows' else 'exact moment balance, eqs. (5)-(9)'
    text = f'{law}, E {actuator.youngs_modulus_pa / 1e6:.4g} MPa'
    if relative_to is not None and actuator.youngs_modulus_pa != relative_to.youngs_modulus_pa:
        text += f' (x{actuator.youngs_modulus_pa / relative_to.youngs_modulus_pa:.3g} ' \
                "of the model's)"
    return text + f', p_dead {actuator.dead_zone_pa / 1e3:g} kPa'


def describe_loop(params: LoopParameters) -> str:
    """Which true plant against which design model, in one line."""
    c = params.controller
    design = {'bellows': 'eq. (10)', 'hooke': 'Hooke stand-in (Table 1 slope)',
              'hooke_fit': 'Hooke stand-in (fitted slope)'}[c.design_model]
    model = (f'design model {design}, E {c.actuator.youngs_modulus_pa / 1e6:.4g} MPa, '
             f'p_dead {c.actuator.dead_zone_pa / 1e3:g} kPa') if c.mode != 'pi' else 'PI'
    true = describe_actuator(params.plant.actuator, params.plant.static_model, c.actuator)
    return f'true plant: {true}; controller {c.mode}: {model}'


def describe_true_plant(params: LoopParameters) -> str:
    """Describe the true plant alone, 'true plant: ...' (for controllers compared on one plant)."""
    return describe_loop(params).split('; controller ')[0]


@dataclass(frozen=True)
class Reach:
    """The reachable maximum of a scenario and the limits it comes from (SI units)."""

    top_rad: float              # the highest level the runner publishes
    true_max_rad: float         # what the true plant holds at pressure_pa
    controller_max_rad: float   # the controller's own reachable maximum (it refuses above)
    pressure_pa: float          # the pressure limit in force
    clamp_pa: float             # the controller's clamp
    plant_max_pa: float         # min(regulator maximum, safety cap) of the plant
    default_clamp: bool         # the clamp is p_dead + (1 - margin) p_crit, not p_max_pa
    pressure_margin: float
    plant: str                  # the true plant, described

    def describe(self) -> str:
        if not math.isfinite(self.true_max_rad):
            return (f'reachable maximum {self.top_rad:.4g} rad: on a bench the true plant is '
                    "not known; the controller's own reachable maximum "
                    f"{self.controller_max_rad:.4f}"
                    f' rad (its design model at its clamp, {self.clamp_pa / 1e3:.2f} kPa), '
                    f'rounded down to {RESOLUTION_RAD:g} rad.')
        if self.clamp_pa <= self.plant_max_pa:
            origin = (f'p_dead + {1.0 - self.pressure_margin:g} p_crit of its nominal model'
                      if self.default_clamp else 'its p_max_pa')
            limit = (f"the controller's clamp ({origin}; the plant's own limit is "
                     f'{self.plant_max_pa / 1e3:.4g} kPa)')
        else:
            limit = (f"the plant's regulator maximum / safety cap (the controller's clamp is "
                     f'{self.clamp_pa / 1e3:.4g} kPa)')
        true_bound = self.true_max_rad - REACH_MARGIN_RAD
        which = ('the true plant' if true_bound <= self.controller_max_rad
                 else "the controller's model")
        return (f'reachable maximum {self.top_rad:.4g} rad ({which} limits it): the true plant '
                f'({self.plant}) holds {self.true_max_rad:.4f} rad at {self.pressure_pa / 1e3:.2f}'
                f' kPa, the pressure limit in force, {limit}; less {REACH_MARGIN_RAD:g} rad '
                f'margin. The controller accepts references up to {self.controller_max_rad:.4f}'
                f' rad (its design model at its clamp). Rounded down to {RESOLUTION_RAD:g} rad.')


def floor_rad(angle_rad: float) -> float:
    """angle_rad rounded down to RESOLUTION_RAD."""
    from plant_sim.staircase import floor_level_rad
    return floor_level_rad(angle_rad, RESOLUTION_RAD)


def reach(params: LoopParameters, bench: bool = False) -> Reach:
    """Return the reachable maximum under the limits in force (see the module docstring).

    bench: the plant is real and unknown; only the controller's reach counts.
    """
    from plant_sim.dynamics import PlantSimulator
    from plant_sim.staircase import true_reachable_max_rad
    c = params.controller
    pressure = min(c.max_pressure_pa, params.plant.max_setpoint_pa)
    true_max = (math.inf if bench else
                true_reachable_max_rad(PlantSimulator(params.plant), pressure))
    top = floor_rad(min(c.max_reference_rad, true_max - REACH_MARGIN_RAD))
    return Reach(top, true_max, c.max_reference_rad, pressure, c.max_pressure_pa,
                 params.plant.max_setpoint_pa, c.p_max_pa is None, c.pressure_margin,
                 describe_actuator(params.plant.actuator, params.plant.static_model,
                                   c.actuator))


@dataclass(frozen=True)
class ReferencePlan:
    """The reference of one run: value(t) for t >= 0 [s] (t = 0: the first message)."""

    kind: str                  # 'step', 'ramp' or 'staircase'
    duration_s: float
    reference_rad: float       # the step's or ramp's target (staircase: its first level)
    reach: Reach
    ramp_s: float = 0.0
    schedule: object = None    # plant_sim.staircase.Schedule of a staircase
    requested: tuple = ()      # the staircase levels as resolved ('max' -> top), in order
    left_out: tuple = ()       # indices of the levels above the reachable maximum
    dwell_s: float = 0.0       # a staircase's time per level

    def value(self, t_s: float) -> float:
        if self.schedule is not None:
            return self.schedule.reference_rad(max(0.0, t_s))
        if self.ramp_s > 0.0:
            return self.reference_rad * min(1.0, max(0.0, t_s) / self.ramp_s)
        return self.reference_rad

    def next_change_s(self, t_s: float) -> float:
        """Return the first time after t_s [s] at which value() changes (inf: never)."""
        if self.schedule is not None:
            later = [s for s in self.schedule.step_times_s if s > t_s]
            return later[0] if later else math.inf
        if self.ramp_s > 0.0 and t_s < self.ramp_s:
            return min(self.ramp_s, (math.floor(t_s / RAMP_PUBLISH_S) + 1) * RAMP_PUBLISH_S)
        return math.inf

    def describe(self) -> str:
        if self.kind == 'staircase':
            levels = ', '.join(f'{v:g}' + (' (left out)' if i in self.left_out else '')
                               for i, v in enumerate(self.requested))
            text = (f'staircase {levels} rad, {self.dwell_s:g} s per level '
                    f'({self.duration_s:g} s)')
            if self.left_out:
                text += ('; a level left out is above the reachable maximum and is not '
                         'published: the previous level is held instead')
        elif self.kind == 'ramp':
            text = (f'ramp 0 -> {self.reference_rad:g} rad in {self.ramp_s:g} s, held until '
                    f'{self.duration_s:g} s')
        else:
            text = f'step to {self.reference_rad:g} rad for {self.duration_s:g} s'
        return f'{text}; {self.reach.describe()}'


def plan_reference(scenario, params: LoopParameters | None = None,
                   bench: bool = False) -> ReferencePlan:
    """Plan the reference the runner publishes for `scenario` (ScenarioError if out of reach).

    bench: on the bench (reach: the controller's only; the scenario's plant
    section has no meaning there).
    """
    from plant_sim.staircase import Schedule, staircase
    params = params or loop_parameters(scenario)
    limits = reach(params, bench)
    if scenario.kind != 'staircase':
        if scenario.reference_rad > limits.top_rad:
            raise ScenarioError(
                f'scenario {scenario.name}: reference {scenario.reference_rad:g} rad is above '
                f'the {limits.describe()} Use a reference up to {limits.top_rad:g} rad.')
        return ReferencePlan(scenario.kind, scenario.duration_s, scenario.reference_rad, limits,
                             scenario.ramp_s)
    requested = staircase(limits.top_rad, scenario.dwell_s, scenario.levels)
    levels, left_out, previous = [], [], requested.initial_rad
    for i, level in enumerate(requested.levels_rad):
        if level > limits.top_rad:
            left_out.append(i)
        else:
            previous = level
        levels.append(previous)
    schedule = Schedule(requested.step_times_s, tuple(levels), requested.initial_rad,
                        requested.end_s)
    return ReferencePlan('staircase', requested.end_s, levels[0], limits, 0.0, schedule,
                         requested.levels_rad, tuple(left_out), scenario.dwell_s)
