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

"""An object in the simulator's way: contact of the bending body with a disc (pure).

The physics is actuator_model.grip's (docs/grip.md): a contact force F on
the flat side at lever arm h takes the moment F h from the pressure, so the
body bends as if the effective pressure were p_eff - F h / G. The plant's
second-order bending (plant_sim.dynamics) then runs on the static angle of
that net pressure:

* soft object (stiffness k [N/m]): penalty F = k * penetration(theta). The
  target theta_s(p_eff - F h / G) falls steeply with theta in contact, so
  the step is linearly implicit in theta (the target's slope is taken at
  the new angle): stable for any k.
* rigid object: a constraint at the contact angle theta_c. Arriving, the
  body stops there (inelastic: omega = 0); held, the constraint force is
  F = G (p_eff - p_free_eff(theta_c)) / h(theta_c); it lets go as soon as that
  force would pull (F <= 0).

ContactDynamics.step advances one internal step; the simulator owns the
pressure chain and the static law and hands its callables in.
"""

import math
from typing import Callable, NamedTuple, Optional

from actuator_model import ActuatorParameters
from actuator_model.grip import (DiscObject, contact_angle_rad, contact_geometry,
                                 pressure_moment_per_pa_m3)


#: Newton iterations per step of a soft contact, and the tolerance on theta [rad].
_MAX_NEWTON = 30
_NEWTON_TOL_RAD = 1e-12


class StaticLaw(NamedTuple):
    """The plant's static law in net moment / G (dead zone removed), SI.

    angle_rad(p), slope_rad_per_pa(p) (0 where held at the limit),
    free_pressure_pa(theta) its inverse, limit_rad the largest angle. Below
    p = 0 (an object pushing harder than the pressure) the law continues
    with its slope at 0: the elastic moment's linear range, bending back.
    """

    angle_rad: Callable[[float], float]
    slope_rad_per_pa: Callable[[float], float]
    free_pressure_pa: Callable[[float], float]
    limit_rad: float


class ZohStep(NamedTuple):
    """Return the coefficients of the implicit contact step, exact for a constant target T.

    theta+ = a11 theta + a12 omega + b1 T, omega+ = a21 theta + a22 omega + b2 T over dt;
    wn [rad/s], zeta, dt [s].
    """

    a11: float
    a12: float
    a21: float
    a22: float
    b1: float
    b2: float
    wn: float
    zeta: float
    dt: float


class ContactDynamics:
    """One object (a DiscObject) against the body of `actuator` (module docstring)."""

    def __init__(self, obj: DiscObject, actuator: ActuatorParameters, law: StaticLaw,
                 zoh: ZohStep):
        if not isinstance(obj, DiscObject):
            raise ValueError(f'grip_object must be a DiscObject, got {obj!r}')
        self.obj = obj
        self._law, self._zoh = law, zoh
        self._length_m = actuator.length_m
        self._g = pressure_moment_per_pa_m3(actuator)
        # ValueError if the object overlaps the straight actuator.
        self.contact_angle_rad: Optional[float] = contact_angle_rad(
            self._length_m, obj, law.limit_rad)
        self._held = False
        if obj.rigid and self.contact_angle_rad is not None:
            geometry = contact_geometry(self.contact_angle_rad, self._length_m, obj)
            self._lever_c = geometry.lever_arm_m
            self._free_c = law.free_pressure_pa(self.contact_angle_rad)
        self.force_n = 0.0

    @property
    def in_contact(self) -> bool:
        return self.force_n > 0.0

    def reset(self) -> None:
        self._held = False
        self.force_n = 0.0

    def carry_over(self, previous: Optional['ContactDynamics']) -> None:
        """Keep the contact state of `previous` if it held the same object (a retune)."""
        if previous is not None and previous.obj == self.obj:
            self._held, self.force_n = previous._held, previous.force_n

    def step(self, p_eff: float, theta: float, omega: float):
        """(theta, omega) after one step at effective pressure p_eff [Pa]; sets force_n [N]."""
        z = self._zoh
        p_eff = max(p_eff, 0.0)  # the dead zone: no pressure moment below it
        if self.contact_angle_rad is None:  # out of reach: free motion
            target = self._law.angle_rad(p_eff)
            self.force_n = 0.0
            return (z.a11 * theta + z.a12 * omega + z.b1 * target,
                    z.a21 * theta + z.a22 * omega + z.b2 * target)
        if self.obj.rigid:
            return self._rigid(p_eff, theta, omega)
        return self._soft(p_eff, theta, omega)

    def _rigid(self, p_eff, theta, omega):
        z, theta_c = self._zoh, self.contact_angle_rad
        hold = self._g * (p_eff - self._free_c) / self._lever_c
        if theta > theta_c:   # placed into the body: it pushes the body back
            theta, omega, self._held = theta_c, 0.0, True
        if self._held:
            if hold > 0.0:
                self.force_n = hold
                return theta_c, 0.0
            self._held = False
        target = self._law.angle_rad(p_eff)
        theta_new = z.a11 * theta + z.a12 * omega + z.b1 * target
        omega_new = z.a21 * theta + z.a22 * omega + z.b2 * target
        if theta_new >= theta_c:
            self._held = True
            self.force_n = max(hold, 0.0)
            return theta_c, 0.0
        self.force_n = 0.0
        return theta_new, omega_new

    def _penetration_lever(self, theta):
        geometry = contact_geometry(theta, self._length_m, self.obj)
        return max(-geometry.gap_m, 0.0), geometry.lever_arm_m

    def _target_slope(self, p_eff, theta):
        """Return the static target theta_s(p_eff - F h / G) at theta, its slope (h' neglected)."""
        k, g = self.obj.stiffness_n_per_m, self._g
        depth, lever = self._penetration_lever(theta)
        p_net = p_eff - k * depth * lever / g
        target = self._law.angle_rad(p_net)
        if depth <= 0.0:
            return target, 0.0
        return target, -self._law.slope_rad_per_pa(p_net) * k * lever * lever / g

    def _soft(self, p_eff, theta, omega):
        z = self._zoh
        target = self._law.angle_rad(p_eff)
        theta_free = z.a11 * theta + z.a12 * omega + z.b1 * target
        if self._penetration_lever(theta)[0] <= 0.0 \
                and self._penetration_lever(theta_free)[0] <= 0.0:
            self.force_n = 0.0  # no contact during this step: the exact free step
            return theta_free, z.a21 * theta + z.a22 * omega + z.b2 * target
        # In contact: backward Euler (L-stable: a stiff object neither rings nor bounces),
        # f(x) = a (x - theta) - dt omega - (w dt)^2 (T(x) - theta) = 0,
        # a = 1 + 2 zeta w dt + (w dt)^2,
        # f rises with x (T falls in contact); bracketed, safeguarded Newton.
        wdt2 = (z.wn * z.dt) ** 2
        a = 1.0 + 2.0 * z.zeta * z.wn * z.dt + wdt2
        high = theta + (z.dt * omega + wdt2 * (self._law.limit_rad - theta)) / a
        low = theta + (z.dt * omega + wdt2 * (self._target_slope(p_eff, high)[0] - theta)) / a
        x = min(max(theta_free, low), high)
        for _ in range(_MAX_NEWTON):
            target, slope = self._target_slope(p_eff, x)
            residual = a * (x - theta) - z.dt * omega - wdt2 * (target - theta)
            if residual > 0.0:
                high = x
            else:
                low = x
            if abs(residual) <= _NEWTON_TOL_RAD or high - low <= _NEWTON_TOL_RAD:
                break
            step_x = x - residual / (a - wdt2 * slope)
            x = step_x if low < step_x < high else 0.5 * (low + high)
        self.force_n = self.obj.stiffness_n_per_m * self._penetration_lever(x)[0]
        return x, (x - theta) / z.dt


def static_slope_bellows(n: float, c1: float, c2: float, c3: float, p_limit_pa: float):
    """Return the slope d theta / d p_eff [rad/Pa] of eq. (10): n C3 / sqrt(C2^2 - 4 C1 C3 p).

    0 at and above the limit; n C3 / C2 at and below p = 0 (the linear continuation).
    """
    def slope(p_eff):
        if p_eff >= p_limit_pa:
            return 0.0
        if p_eff <= 0.0:
            return n * c3 / c2
        return n * c3 / math.sqrt(c2 * c2 - 4.0 * c1 * c3 * p_eff)
    return slope
