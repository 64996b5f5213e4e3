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

"""The pressure limit every node that applies or commands pressure starts with (pure Python).

The nominal actuator (Table 1 with the nominal dead zone, the model
`overrides.resolve_actuator({})` gives) is rated up to

    p_rated = min(60 kPa, p_dead + (1 - RATED_MARGIN) p_crit)        [Pa]

p_crit (eq. 10 at theta_crit) is the pressure at which the bellows reach
their critical angle: the model's angle has no finite inverse there and the
real bellows balloon past it (docs/safety.md, "The pressure limit"). The
margin of 5 % keeps a command short of that point for a stiffness 5 % below
the nominal one (15.90 kPa for the nominal actuator; docs/safety.md gives the
derivation and the figures measured at it).
The 60 kPa of the safety regulator keep their one home in `rig`.

The limit is a fact of the NOMINAL actuator, computed once: a parameter
that changes the model at run time (a dead zone, a Young's modulus) can
lower what a controller commands, never raise a node's limit.
"""

from .bellows import critical_pressure_pa
from .overrides import resolve_actuator
from .parameters import ActuatorParameters
from .rig import SAFETY_CAP_PA

#: Fraction of p_crit kept below the critical pressure.
RATED_MARGIN = 0.05


def rated_pressure_pa(actuator: ActuatorParameters, margin: float = RATED_MARGIN) -> float:
    """min(60 kPa, p_dead + (1 - margin) p_crit) of `actuator` [Pa]; margin in [0, 1)."""
    margin = float(margin)
    if not 0.0 <= margin < 1.0:
        raise ValueError(f'margin must be in [0, 1), got {margin!r}')
    return min(SAFETY_CAP_PA,
               actuator.dead_zone_pa + (1.0 - margin) * critical_pressure_pa(actuator))


#: The nominal actuator's rated limit [Pa] (15.90 kPa): every node's default pressure limit.
NOMINAL_RATED_PRESSURE_PA = rated_pressure_pa(resolve_actuator({}))
