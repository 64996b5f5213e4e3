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

"""Operators of the robust right coprime factorization (eqs. 14-20), in SI units.

Signals (Figure 6/7 of the paper): u = pressure [Pa], w = "omega", the
quasi-state of the factorization [m^2], y = bending angle [rad].

    P = N o D^-1 : u --D^-1--> w --N--> y,  the model eq. (10).
    N(w)     = (n C2 - w) / (2 C1)                       eq. (17)  m^2 -> rad
    N^-1(y)  = n C2 - 2 C1 y                                       rad -> m^2
    D^-1(u)  = n sqrt(C2^2 - 4 C1 C3 (u - p_dead)^+)     eq. (18)  Pa  -> m^2
    D(w)     = p_dead + (n^2 C2^2 - w^2) / (4 C1 C3 n^2)           m^2 -> Pa
    B(u)     = K u,  B^-1(x) = x / K                     eq. (19)  Pa <-> m^2
    A(y)     = (I - B D) N^-1 (y)                        eq. (20)  rad -> m^2
             = n C2 - K p_dead - (2 C1 + K C2/(n C3)) y + K C1/(n^2 C3) y^2

K is in m^2/Pa. The printed expansion of eq. (20) has "n C1" for 2 C1 and
"K C2/(n^2 C3)" for K C2/(n C3); `printed_a_m2` keeps it to show that it
violates the Bezout identity A N + B D = I (eq. 14 with M = I). See
docs/controller.md for the derivation, the dead zone and the sign of K.
"""

import math

import numpy as np

from actuator_model import ActuatorParameters, OutOfRangeError, coefficients, critical_angle_rad


def _out(value, like):
    return float(value) if np.ndim(like) == 0 else value


class Operators:
    """N, N^-1, D, D^-1, B, B^-1 and A for a nominal actuator and a gain K [m^2/Pa].

    All methods are vectorised (numpy arrays in, arrays out; floats in, floats out).
    The dead zone p_dead of the nominal model is part of D and D^-1, so
    D(N^-1(y)) equals actuator_model.pressure_from_angle(y) for y > 0 (at
    y = 0 D takes the right limit p_dead, which keeps A continuous).
    """

    def __init__(self, actuator: ActuatorParameters, k_m2_per_pa: float):
        if not isinstance(actuator, ActuatorParameters):
            raise ValueError(f'actuator must be ActuatorParameters, got {actuator!r}')
        k = float(k_m2_per_pa)
        if not math.isfinite(k) or k == 0.0:
            raise ValueError(f'K must be finite and nonzero (B = K u must be invertible), '
                             f'got {k_m2_per_pa!r} m^2/Pa')
        self.actuator = actuator
        self.k_m2_per_pa = k
        c1, c2, c3 = coefficients(actuator)
        self.c1_m2, self.c2_m2, self.c3_m2_per_pa = c1, c2, c3
        self.n = float(actuator.n_bellows)
        self.p_dead_pa = float(actuator.dead_zone_pa)
        self.w_max_m2 = self.n * c2                     # w at y = 0 (u <= p_dead)
        self.p_crit_pa = c2 * c2 / (4.0 * c1 * c3)      # effective pressure at w = 0
        self.theta_crit_rad = critical_angle_rad(actuator)
        self._d_scale = 1.0 / (4.0 * c1 * c3 * self.n**2)

    # --- N: w [m^2] -> y [rad], eq. (17) -------------------------------------------
    def n_op(self, w_m2):
        """Return y = N(w) = (n C2 - w) / (2 C1) [rad], eq. (17); affine, stable."""
        return (self.w_max_m2 - np.asarray(w_m2, dtype=float)) / (2.0 * self.c1_m2) \
            if np.ndim(w_m2) else (self.w_max_m2 - float(w_m2)) / (2.0 * self.c1_m2)

    def n_inv(self, angle_rad):
        """Return w = N^-1(y) = n C2 - 2 C1 y [m^2] (inverse of eq. 17)."""
        y = np.asarray(angle_rad, dtype=float) if np.ndim(angle_rad) else float(angle_rad)
        return self.w_max_m2 - 2.0 * self.c1_m2 * y

    # --- D^-1: u [Pa] -> w [m^2], eq. (18); D: w -> u ------------------------------
    def d_inv(self, pressure_pa):
        """Return w = D^-1(u) = n sqrt(C2^2 - 4 C1 C3 max(0, u - p_dead)) [m^2], eq. (18).

        The "potentially unstable factor" of the paper: real only for
        u - p_dead <= p_crit = C2^2 / (4 C1 C3). Raises OutOfRangeError beyond,
        ValueError for non-finite or negative pressure.
        """
        u = np.asarray(pressure_pa, dtype=float)
        if not np.all(np.isfinite(u)):
            raise ValueError(f'pressure must be finite, got {pressure_pa!r} Pa')
        if np.any(u < 0.0):
            raise OutOfRangeError(f'pressure must be >= 0 Pa, got {np.min(u):.6g} Pa')
        p_eff = np.maximum(u - self.p_dead_pa, 0.0)
        if np.any(p_eff > self.p_crit_pa * (1.0 + 1e-12)):
            raise OutOfRangeError(
                f'pressure {np.max(u):.6g} Pa is above p_dead + p_crit = '
                f'{self.p_dead_pa + self.p_crit_pa:.6g} Pa: D^-1 (eq. 18) has no real value')
        root = np.maximum(self.c2_m2**2 - 4.0 * self.c1_m2 * self.c3_m2_per_pa * p_eff, 0.0)
        return _out(self.n * np.sqrt(root), pressure_pa)

    def d_op(self, w_m2):
        """Return u = D(w) = p_dead + (n^2 C2^2 - w^2) / (4 C1 C3 n^2) [Pa], eq. (18) inverted."""
        w = np.asarray(w_m2, dtype=float) if np.ndim(w_m2) else float(w_m2)
        return self.p_dead_pa + (self.w_max_m2**2 - w * w) * self._d_scale

    def d_prime(self, w_m2):
        """dD/dw = -w / (2 C1 C3 n^2) [Pa/m^2] (< 0 inside the range)."""
        w = np.asarray(w_m2, dtype=float) if np.ndim(w_m2) else float(w_m2)
        return -2.0 * w * self._d_scale

    # --- B: u [Pa] <-> [m^2], eq. (19) ---------------------------------------------
    def b_op(self, pressure_pa):
        """B(u) = K u [m^2], eq. (19)."""
        return self.k_m2_per_pa * (np.asarray(pressure_pa, dtype=float)
                                   if np.ndim(pressure_pa) else float(pressure_pa))

    def b_inv(self, x_m2):
        """B^-1(x) = x / K [Pa]."""
        return (np.asarray(x_m2, dtype=float) if np.ndim(x_m2) else float(x_m2)) \
            / self.k_m2_per_pa

    # --- A: y [rad] -> [m^2], eq. (20) corrected -----------------------------------
    def a_op(self, angle_rad):
        """A(y) = (I - B D) N^-1 (y) [m^2], eq. (20) expanded correctly.

        A(y) = n C2 - K p_dead - (2 C1 + K C2 / (n C3)) y + (K C1 / (n^2 C3)) y^2.
        """
        y = np.asarray(angle_rad, dtype=float) if np.ndim(angle_rad) else float(angle_rad)
        k, c1, c2, c3, n = self.k_m2_per_pa, self.c1_m2, self.c2_m2, self.c3_m2_per_pa, self.n
        return (n * c2 - k * self.p_dead_pa - (2.0 * c1 + k * c2 / (n * c3)) * y
                + (k * c1 / (n * n * c3)) * y * y)

    def printed_a_m2(self, angle_rad):
        """Eq. (20) exactly as printed (wrong coefficients): kept only to document the typo.

        n C2 - (n C1 + K C2/(n^2 C3)) y + (K C1/(n^2 C3)) y^2.
        """
        y = np.asarray(angle_rad, dtype=float)
        k, c1, c2, c3, n = self.k_m2_per_pa, self.c1_m2, self.c2_m2, self.c3_m2_per_pa, self.n
        value = n * c2 - (n * c1 + k * c2 / (n * n * c3)) * y + (k * c1 / (n * n * c3)) * y * y
        return _out(value, angle_rad)

    # --- the sampled inner loop ------------------------------------------------------
    def model_pressure_pa(self, angle_rad):
        """p(y) = D(N^-1(y)) [Pa]: the nominal model's pressure for angle y (eq. 10 inverted)."""
        return self.d_op(self.n_inv(angle_rad))

    def inner_loop_gain(self, angle_rad):
        """Per-sample gain 1 - 1/(K D'(w)), w = N^-1(y), of the sampled loop u = B^-1(r~ - A(y)).

        |gain| < 1 is the contraction condition (docs/controller.md, section 5).
        """
        return 1.0 - 1.0 / (self.k_m2_per_pa * self.d_prime(self.n_inv(angle_rad)))


def deadbeat_k_m2_per_pa(actuator: ActuatorParameters, angle_rad: float) -> float:
    """K = 1 / D'(N^-1(y)) [m^2/Pa]: the gain that makes the sampled inner loop deadbeat at y.

    Negative, because D is decreasing in w (eq. 18 inverted).
    """
    ops = Operators(actuator, -1.0)
    return 1.0 / ops.d_prime(ops.n_inv(angle_rad))


def stable_angle_range_rad(actuator: ActuatorParameters, k_m2_per_pa: float):
    """Angles [rad] where the sampled inner loop contracts: |1 - 1/(K D'(N^-1(y)))| < 1.

    Returns (low, high) of the interval inside [0, theta_crit], or None if empty.
    K D' must lie in (1/2, inf): K < 0 and |D'(w)| > 1/(2|K|), i.e.
    w > n^2 C1 C3 / |K|, i.e. y < (n C2 - n^2 C1 C3 / |K|) / (2 C1).
    """
    ops = Operators(actuator, k_m2_per_pa)
    if k_m2_per_pa > 0:
        return None
    w_min = ops.n**2 * ops.c1_m2 * ops.c3_m2_per_pa / abs(k_m2_per_pa)
    high = min(float(ops.n_op(w_min)), ops.theta_crit_rad)
    if high <= 0.0:
        return None
    return (0.0, high)
