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

"""The actuator that a node's parameters describe: one override rule for every user.

The plant (the TRUE actuator), the controller (its NOMINAL model) and the
analysis of a recorded run all describe an actuator with three parameters:
`actuator_yaml` (an ActuatorParameters file, '' for Table 1) and the two
numbers that differ most between actuators and are set most often,
`youngs_modulus_pa` and `dead_zone_pa`. `resolve_actuator` is the only
place that turns them into ActuatorParameters:

* Without a file: Table 1 with both numbers as given (their defaults
  included: E of Table 1 and the nominal dead zone of 2 kPa).
* With a file: the file, and each of the two numbers replaces the file's
  value only when it differs from its default (OVERRIDE_DEFAULTS). A value at
  its default means "as the file says", so parameter files that list every
  default (the shipped YAMLs, the experiment runner's) do not silently undo
  a fitted actuator file. The one thing this cannot express is "the default
  value over a file that says otherwise": edit the file for that.

Pure (no rclpy); imported by plant_sim, operator_controller and the analysis.
"""

import math
import numbers
from typing import Mapping, Optional

from .parameters import TABLE1, ActuatorParameters
from .rig import NOMINAL_DEAD_ZONE_PA


#: The parameters that may override an actuator file, with their node defaults.
OVERRIDE_DEFAULTS = {'youngs_modulus_pa': TABLE1.youngs_modulus_pa,
                     'dead_zone_pa': NOMINAL_DEAD_ZONE_PA}

#: Name of the file parameter.
ACTUATOR_YAML = 'actuator_yaml'


def _is_default(name: str, value) -> bool:
    default = OVERRIDE_DEFAULTS[name]
    return isinstance(value, numbers.Real) and math.isclose(value, default, rel_tol=1e-12,
                                                           abs_tol=0.0)


def resolve_actuator(values: Mapping,
                     file_actuator: Optional[ActuatorParameters] = None) -> ActuatorParameters:
    """ActuatorParameters from parameter values (see the module docstring for the rule).

    `values` may hold `actuator_yaml`, `youngs_modulus_pa` and `dead_zone_pa`
    (missing keys: '' and OVERRIDE_DEFAULTS; other keys are ignored).
    `file_actuator`: the actuator of values['actuator_yaml'] if the caller has
    loaded it already (a node loads its read-only file once); else it is
    loaded here. ValueError (naming field and value) if the result is invalid;
    OSError if the file cannot be read.
    """
    path = values.get(ACTUATOR_YAML, '') or ''
    numbers_given = {name: values.get(name, default)
                     for name, default in OVERRIDE_DEFAULTS.items()}
    if not path:
        return TABLE1.replace(**numbers_given)
    actuator = file_actuator if file_actuator is not None \
        else ActuatorParameters.from_yaml(path)
    changes = {name: value for name, value in numbers_given.items()
               if not _is_default(name, value)}
    return actuator.replace(**changes) if changes else actuator


def effective_values(actuator: ActuatorParameters) -> dict:
    """{name: value} of the override parameters that describe `actuator` (for read-back)."""
    return {name: getattr(actuator, name) for name in OVERRIDE_DEFAULTS}


def refused_update(updates: Mapping, actuator: ActuatorParameters) -> Optional[str]:
    """Why a run-time update of an override parameter would not take effect, or None.

    `actuator`: the resolve_actuator result with the update applied. Setting
    youngs_modulus_pa or dead_zone_pa to its default while a file says
    otherwise means "as the file says" under the rule above, so the value
    set would silently not be the value in force: such an update is refused.
    """
    for name in sorted(OVERRIDE_DEFAULTS.keys() & updates.keys()):
        in_force = getattr(actuator, name)
        if in_force != updates[name]:
            return (f'{name} = {updates[name]:g} is its default, which means "as actuator_yaml '
                    f'says" ({in_force:g}); edit the file to use the default value')
    return None
