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

"""Discrete PI tracker with conditional-integration anti-windup (no rclpy).

    x_k = x_{k-1} + ki T e_k            (backward Euler, integral state x)
    v_k = kp e_k + x_k

This is eq. (21), C(e) = ki int e + kp e, sampled with period T. It is used
by both controllers: in the operator controller e is an angle error [rad]
and v a virtual angle [rad] (kp [1], ki [1/s]); in the baseline PI v is a
pressure [Pa] (kp [Pa/rad], ki [Pa/(rad s)]).

Anti-windup is the caller's decision (it knows the actuator limits): pass
freeze=True (or a fraction of the increment) to `step` and the integral
keeps its value (or moves only part of the way). `track` sets the
integral so that the output equals a given value (bumpless transfer).
"""

import math


def require_finite(name, value, unit=''):
    """float(value), or ValueError naming `name` (and its unit) if it is NaN or inf."""
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f'{name} must be finite, got {value!r} {unit}'.rstrip())
    return value


class PITracker:
    """PI with integral state; gains in the units of its caller (see module doc)."""

    def __init__(self, kp: float, ki_per_s: float, period_s: float):
        self.kp = require_finite('kp', kp)
        self.ki_per_s = require_finite('ki', ki_per_s)
        self.period_s = require_finite('period_s', period_s)
        if self.period_s <= 0.0:
            raise ValueError(f'period_s must be > 0, got {period_s!r} s')
        self._integral = 0.0

    @property
    def integral(self) -> float:
        """The integral state x (already multiplied by ki), in the output's unit."""
        return self._integral

    def reset(self, integral: float = 0.0) -> None:
        self._integral = require_finite('integral', integral)

    def increment(self, error: float) -> float:
        """Return ki T e: what step(error) would add to the integral."""
        return self.ki_per_s * self.period_s * error

    def output(self, error: float, freeze: bool = False) -> float:
        """Return v = kp e + x + (ki T e unless freeze), without changing the state."""
        x = self._integral if freeze else self._integral + self.increment(error)
        return self.kp * error + x

    def step(self, error: float, freeze: bool = False, fraction: float = 1.0) -> float:
        """Advance one sample: add fraction * ki T e (nothing if freeze); return v = kp e + x.

        fraction in [0, 1] lets anti-windup integrate only up to an actuator limit.
        """
        if not freeze:
            self._integral += fraction * self.increment(error)
        return self.kp * error + self._integral

    def track(self, output: float, error: float) -> None:
        """Set x so that kp e + x equals `output` (bumpless start from a known output)."""
        self._integral = require_finite('output', output) - self.kp * float(error)
