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

"""Static design models the controller inverts: the bellows model and a previous-model stand-in.

A design model is the nominal static map from chamber pressure p [Pa] to
bending angle y [rad] with a dead zone p_dead:

    y = Y(p_eff),  p_eff = max(0, p - p_dead) [Pa],   p_eff = Z(y) its inverse.

Z(y) is what the controller works in ("effective pressure of an angle"):
for the true plant of the same family with a different Young's modulus,
Z(y_true) = (p - p_dead) / alpha exactly, alpha = E_true / E_nominal
(eq. 10 depends on p only through p_eff / p_crit and p_crit is
proportional to E), so the unknown E is one gain in the Z domain
(docs/controller.md, section 6).

* BellowsModel: eq. (10) of the paper (neo-Hookean bellows), Y(p) =
  n (C2 - sqrt(C2^2 - 4 C1 C3 p)) / (2 C1), Z(y) = y (n C2 - C1 y) / (n^2 C3),
  defined for p_eff <= p_crit (y <= theta_crit).
* HookeModel: the same moment balance with Hooke's law sigma = E eps instead
  of the neo-Hookean law (eq. 1, Fig. 2's comparator): the elastic moments
  become linear in the angle and Y(p) = s p, s = n C3 / C2 with Table 1 (the
  slope of eq. 10 at p = 0) or fitted (`fit_hooke_model`). It stands in for
  the previous model [12], whose equations the paper does not print; the
  paper says that model left out the bellows' neo-Hookean elasticity.

Scalar methods are plain float arithmetic (the controller calls them every
sample); the tests check them against actuator_model.
"""

import math

import numpy as np

from actuator_model import ActuatorParameters, angle_from_pressure, coefficients


class StaticModel:
    """Common part: the actuator it was built for and its dead zone (subclasses give Y, Z)."""

    name = ''

    def __init__(self, actuator: ActuatorParameters):
        if not isinstance(actuator, ActuatorParameters):
            raise ValueError(f'actuator must be ActuatorParameters, got {actuator!r}')
        self.actuator = actuator
        self.dead_zone_pa = float(actuator.dead_zone_pa)

    def reachable_angle_rad(self, pressure_pa: float) -> float:
        """Return the model's angle at chamber pressure pressure_pa [Pa] (the limit in force)."""
        return self.angle_rad(float(pressure_pa) - self.dead_zone_pa)


class BellowsModel(StaticModel):
    """Eq. (10) with the dead zone of `actuator` (the NOMINAL model of the design)."""

    name = 'bellows'

    def __init__(self, actuator: ActuatorParameters):
        super().__init__(actuator)
        c1, c2, c3 = coefficients(actuator)
        n = float(actuator.n_bellows)
        self.p_crit_pa = c2 * c2 / (4.0 * c1 * c3)
        self.theta_crit_rad = n * c2 / (2.0 * c1)
        self._c1, self._c2, self._c3, self._n = c1, c2, c3, n

    def effective_pressure_pa(self, angle_rad: float) -> float:
        """Z(y) = y (n C2 - C1 y) / (n^2 C3) [Pa], y clipped to [0, theta_crit]."""
        y = min(max(float(angle_rad), 0.0), self.theta_crit_rad)
        return y * (self._n * self._c2 - self._c1 * y) / (self._n * self._n * self._c3)

    def angle_rad(self, effective_pressure_pa: float) -> float:
        """Y(p_eff) [rad], eq. (10), p_eff clipped to [0, p_crit]; no cancellation at small p."""
        p = min(max(float(effective_pressure_pa), 0.0), self.p_crit_pa)
        c1, c2, c3 = self._c1, self._c2, self._c3
        root = math.sqrt(max(c2 * c2 - 4.0 * c1 * c3 * p, 0.0))
        return 2.0 * self._n * c3 * p / (c2 + root)


class HookeModel(StaticModel):
    """Previous-model stand-in: Hooke's law in the same balance, Y(p_eff) = s p_eff."""

    name = 'hooke'

    def __init__(self, actuator: ActuatorParameters, slope_rad_per_pa: float = None):
        super().__init__(actuator)
        c1, c2, c3 = coefficients(actuator)
        s = actuator.n_bellows * c3 / c2 if slope_rad_per_pa is None else float(slope_rad_per_pa)
        if not (math.isfinite(s) and s > 0.0):
            raise ValueError(f'slope must be finite and > 0, got {slope_rad_per_pa!r} rad/Pa')
        self.slope_rad_per_pa_value = s

    def effective_pressure_pa(self, angle_rad: float) -> float:
        return max(float(angle_rad), 0.0) / self.slope_rad_per_pa_value

    def angle_rad(self, effective_pressure_pa: float) -> float:
        return max(float(effective_pressure_pa), 0.0) * self.slope_rad_per_pa_value


def fit_hooke_model(actuator: ActuatorParameters, max_pressure_pa: float,
                    points: int = 1001) -> HookeModel:
    """Return the Hooke stand-in with its slope fitted to eq. (10) of `actuator`.

    The fit runs over 0 ... max_pressure_pa: least squares in angle on a
    uniform pressure grid, s = sum(theta p) / sum(p^2) (p effective), the
    previous model as its authors would have identified it on this actuator
    over the operating range (docs/controller.md, section 12).
    """
    top = float(max_pressure_pa) - actuator.dead_zone_pa
    if not top > 0.0:
        raise ValueError(f'max_pressure_pa must be above the dead zone, got {max_pressure_pa!r}')
    p_eff = np.linspace(0.0, top, int(points))
    theta = angle_from_pressure(p_eff + actuator.dead_zone_pa, actuator)
    return HookeModel(actuator, float(np.sum(theta * p_eff) / np.sum(p_eff * p_eff)))


DESIGN_MODELS = ('bellows', 'hooke', 'hooke_fit')


def make_design_model(name: str, actuator: ActuatorParameters, max_pressure_pa: float):
    """Return the design model `name` for `actuator`.

    'bellows' (eq. 10), 'hooke' (Table 1 slope) or 'hooke_fit' (fitted up to
    max_pressure_pa).
    """
    if name == 'bellows':
        return BellowsModel(actuator)
    if name == 'hooke':
        return HookeModel(actuator)
    if name == 'hooke_fit':
        return fit_hooke_model(actuator, max_pressure_pa)
    raise ValueError(f'design model must be one of {", ".join(DESIGN_MODELS)}, got {name!r}')
