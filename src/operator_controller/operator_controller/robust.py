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

"""Robust stability of the factorised loop, eqs. (15)-(16) of the paper (no rclpy).

The true plant P~ = (N + dN) D^-1 keeps the nominal D^-1 (eq. 18), so the
perturbed stable factor is (N + dN)(w) = P~(D(w)): the TRUE angle for the
pressure the nominal model assigns to w. Eq. (15) with M = I asks

    || A (N + dN) - A N ||_Lip < 1,     Q(w) = A(P~(D(w))) - A(N(w))  [m^2 -> m^2]

with the Lipschitz norm of eq. (16), sup |Q(w1) - Q(w2)| / |w1 - w2|, over
the operating range of w. Q is dimensionless (m^2 per m^2). Two estimates:

* model based (`lipschitz_for_plant`): Q on a fine grid of w, the sup of the
  difference quotients of neighbours (the derivative sup, which is the
  Lipschitz constant of a piecewise-smooth function on an interval) and of
  randomly sampled pairs (a check, never larger for such functions);
* from recorded signals (`lipschitz_from_signals`): arrays of pressure u_k
  and angle y_k measured on the plant give w_k = D^-1(u_k) and
  Q_k = A(y_k) - A(N(w_k)); the norm is the largest |Q_i - Q_j| / |w_i - w_j|
  over all pairs whose w differ by more than a threshold (noise would blow
  up quotients of near-equal w).

For the default loop (operator_loop.OperatorLoopController, A = 0) Q is
identically 0 and eq. (15) holds for every dN: it says nothing about that
loop, whose stability rests on C (stability.pi_loop_spectral_radius,
docs/controller.md).
"""

import math
from typing import NamedTuple

import numpy as np

from actuator_model import ActuatorParameters, angle_from_pressure_saturated, critical_pressure_pa

from .operators import Operators


def lipschitz_norm(values, points, pairs: int = 20000, seed: int = 0) -> float:
    """Lipschitz norm (eq. 16) of samples values = f(points) of a function on an interval.

    max over neighbour quotients |f_i+1 - f_i| / |x_i+1 - x_i| (sorted x) and
    over `pairs` random pairs. Units: those of f per unit of x.
    """
    x = np.asarray(points, dtype=float).ravel()
    f = np.asarray(values, dtype=float).ravel()
    if x.shape != f.shape or x.size < 2:
        raise ValueError(f'need >= 2 points and values of equal length, got {x.size}, {f.size}')
    order = np.argsort(x)
    x, f = x[order], f[order]
    dx = np.diff(x)
    keep = dx > 0
    if not np.any(keep):
        raise ValueError('points must not all be equal')
    best = float(np.max(np.abs(np.diff(f)[keep]) / dx[keep]))
    if pairs:
        rng = np.random.default_rng(seed)
        i, j = rng.integers(0, x.size, (2, pairs))
        dxp = np.abs(x[i] - x[j])
        ok = dxp > 0
        if np.any(ok):
            best = max(best, float(np.max(np.abs(f[i] - f[j])[ok] / dxp[ok])))
    return best


def true_angle_function(true_plant):
    """Return a callable p [Pa] -> true static angle [rad].

    true_plant itself if callable, else eq. (10) of the ActuatorParameters
    true_plant, saturated at theta_crit above its p_dead + p_crit.
    """
    if callable(true_plant):
        return true_plant
    return lambda pressure: angle_from_pressure_saturated(pressure, true_plant).value


def perturbed_factor_rad(operators: Operators, true_plant, w_m2):
    """(N + dN)(w) = P~(D(w)) [rad]: the true angle for the nominal pressure D(w).

    true_plant: ActuatorParameters (eq. 10 truth) or a callable p [Pa] -> angle [rad]
    (for instance the exact moment balance).
    """
    pressure = operators.d_op(np.asarray(w_m2, dtype=float))
    return np.asarray(true_angle_function(true_plant)(pressure), dtype=float)


def robustness_operator(operators: Operators, true_plant, w_m2):
    """Q(w) = A((N + dN)(w)) - A(N(w)) [m^2] of eq. (15)."""
    w = np.asarray(w_m2, dtype=float)
    return (operators.a_op(perturbed_factor_rad(operators, true_plant, w))
            - operators.a_op(operators.n_op(w)))


def operating_w_grid(operators: Operators, angle_range_rad=(0.0, 3.5), points: int = 2001):
    """Return w = N^-1(y) [m^2] for y on a uniform grid of the operating angle range [rad]."""
    low, high = angle_range_rad
    if not 0.0 <= low < high <= operators.theta_crit_rad:
        raise ValueError(f'angle range {angle_range_rad!r} rad must satisfy 0 <= low < high <= '
                         f'theta_crit = {operators.theta_crit_rad:.6g} rad')
    return operators.n_inv(np.linspace(low, high, points))


def lipschitz_for_plant(operators: Operators, true_plant,
                        angle_range_rad=(0.0, 3.5), points: int = 2001) -> float:
    """Return ||A(N + dN) - A N||_Lip over the operating range (model based, dimensionless).

    inf when the true plant is eq. (10) (ActuatorParameters) and the nominal
    pressures of the range reach its p_dead + p_crit: there its angle has an
    infinite slope (the square root of eq. 10 vanishes), so Q has no finite
    Lipschitz constant, and finite grids only give values that grow without
    bound as the grid is refined (44.6 at 2001 points, 1645 at 2 million for
    E x0.8 with no true dead zone).
    """
    w = operating_w_grid(operators, angle_range_rad, points)
    if isinstance(true_plant, ActuatorParameters):
        top = float(np.max(operators.d_op(w)))
        if top >= true_plant.dead_zone_pa + critical_pressure_pa(true_plant):
            return math.inf
    return lipschitz_norm(robustness_operator(operators, true_plant, w), w)


class SignalEstimate(NamedTuple):
    """Lipschitz norm from records: the norm, and per sample the largest quotient so far."""

    norm: float
    running_norm: np.ndarray
    w_m2: np.ndarray
    q_m2: np.ndarray


def lipschitz_from_signals(pressure_pa, angle_rad, operators: Operators,
                           min_dw_fraction: float = 0.01) -> SignalEstimate:
    """Estimate eq. (15) from recorded chamber pressure u_k [Pa] and angle y_k [rad].

    w_k = D^-1(u_k) (nominal, pressures clipped into the model range),
    Q_k = A(y_k) - A(N(w_k)); pairs with |w_i - w_j| below min_dw_fraction of
    the recorded w span are skipped. Samples inside the nominal dead zone
    (u <= p_dead, where D^-1 is constant) carry no information and are dropped.
    """
    u = np.asarray(pressure_pa, dtype=float).ravel()
    y = np.asarray(angle_rad, dtype=float).ravel()
    if u.shape != y.shape or u.size < 2:
        raise ValueError(f'need >= 2 samples of pressure and angle, got {u.size}, {y.size}')
    if not (np.all(np.isfinite(u)) and np.all(np.isfinite(y))):
        raise ValueError('pressure and angle records must be finite')
    p_top = operators.p_dead_pa + operators.p_crit_pa
    informative = u > operators.p_dead_pa
    w = operators.d_inv(np.clip(u, 0.0, p_top))
    y_model = np.clip(y, 0.0, operators.theta_crit_rad)
    q = operators.a_op(y_model) - operators.a_op(operators.n_op(w))
    running = np.full(u.size, math.nan)
    idx = np.nonzero(informative)[0]
    if idx.size < 2:
        return SignalEstimate(math.nan, running, w, q)
    span = float(np.ptp(w[idx]))
    threshold = max(min_dw_fraction * span, 1e-300)
    best = 0.0
    seen = []
    for k in idx:
        if seen:
            prev = np.asarray(seen)
            dw = np.abs(w[prev] - w[k])
            ok = dw > threshold
            if np.any(ok):
                best = max(best, float(np.max(np.abs(q[prev][ok] - q[k]) / dw[ok])))
        seen.append(k)
        running[k] = best
    return SignalEstimate(best, running, w, q)
