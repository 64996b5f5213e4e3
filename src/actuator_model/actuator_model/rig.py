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

"""The rig around the actuator: the numbers the simulator, the controller and the drivers share.

Pure Python, one home for each fact (the plant's true defaults, the
controller's nominal lag model and the regulator driver's clamp import them):

* SAFETY_CAP_PA: the paper's safety regulator (§4, Fig. 10: "the safety
  regulator then converts the pressure to at most 60 kPa so as to avoid
  breaking the actuator"). No command is ever above it.
* NOMINAL_DEAD_ZONE_PA: the dead zone the nodes assume when nothing says
  otherwise. The paper gives no number; Figs. 5 and 12 show one of this order
  (docs/plant_sim.md, "Defaults and why").
* NOMINAL_LAG: the dynamics between a pressure command and the angle that
  the paper's static model leaves out: first-order regulator lag, tube
  delay, second-order bending. Assumptions argued in docs/plant_sim.md
  ("Defaults and why"), to be replaced by measurements on a bench.
"""

from dataclasses import dataclass

#: The paper's safety regulator [Pa] (§4).
SAFETY_CAP_PA = 60e3

#: Dead zone p_dead [Pa] assumed when nothing says otherwise.
NOMINAL_DEAD_ZONE_PA = 2000.0


@dataclass(frozen=True)
class RigDynamics:
    """Pressure-command-to-angle dynamics of the rig (SI units)."""

    regulator_time_constant_s: float = 0.05
    tube_delay_s: float = 0.02
    natural_frequency_rad_s: float = 30.0
    damping_ratio: float = 0.7


#: The nominal rig (docs/plant_sim.md, "Defaults and why").
NOMINAL_LAG = RigDynamics()
