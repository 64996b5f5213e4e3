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

"""Pressure -> bending angle model of the bellows actuator, eqs. (10)-(13), in SI.

Pressure in Pa, angle in rad. With p in Pa and E in Pa, C1 and C2 are in m^2
and C3 in m^2/Pa, so C3*p is in m^2 (see docs/model.md for why the paper's
"kPa" label cannot be meant literally).

The closed form has a real solution only up to the critical pressure
p_crit = C2^2 / (4 C1 C3), where theta reaches theta_crit = n C2 / (2 C1).
The strict functions raise OutOfRangeError outside the valid range; the
`*_saturated` functions clip and return a mask saying where they clipped.
"""

from typing import NamedTuple

import numpy as np

from .parameters import ActuatorParameters


class OutOfRangeError(ValueError):
    """A pressure or angle outside the range where eq. (10) has a real solution."""


class BellowsCoefficients(NamedTuple):
    """C1 [m^2], C2 [m^2], C3 [m^2/Pa] of eqs. (11)-(13)."""

    c1_m2: float
    c2_m2: float
    c3_m2_per_pa: float


class Saturated(NamedTuple):
    """Result of a saturating function: the value and where the input was clipped."""

    value: object
    clipped: object


def coefficients(params: ActuatorParameters) -> BellowsCoefficients:
    """Return the geometry constants (C1, C2, C3) of eqs. (11)-(13).

    C1 = (R2^4 - R1^4)/(2 l^2) (11), C2 = 3 (R2^3 - R1^3)/(4 l) (12),
    C3 = 4 (r2^3 - (r1 + t)^3)/(E t) (13).
    """
    l_m = params.unit_length_m
    c1 = (params.large_radius_m**4 - params.small_radius_m**4) / (2.0 * l_m**2)
    c2 = 3.0 * (params.large_radius_m**3 - params.small_radius_m**3) / (4.0 * l_m)
    inner = params.small_inner_radius_m + params.thickness_m
    c3 = 4.0 * (params.large_inner_radius_m**3 - inner**3) / (
        params.youngs_modulus_pa * params.thickness_m)
    return BellowsCoefficients(c1, c2, c3)


def critical_pressure_pa(params: ActuatorParameters) -> float:
    """Effective pressure where the root of eq. (10) vanishes: C2^2/(4 C1 C3)."""
    c1, c2, c3 = coefficients(params)
    return c2**2 / (4.0 * c1 * c3)


def critical_angle_rad(params: ActuatorParameters) -> float:
    """Largest angle eq. (10) reaches, at p_crit: n C2 / (2 C1)."""
    c1, c2, _ = coefficients(params)
    return params.n_bellows * c2 / (2.0 * c1)


def max_command_pressure_pa(params: ActuatorParameters) -> float:
    """Largest commanded pressure inside the valid range: p_dead + p_crit."""
    return params.dead_zone_pa + critical_pressure_pa(params)


def effective_pressure_pa(pressure_pa, dead_zone_pa):
    """Dead zone of the experiment (Figs. 5, 12): p_eff = max(0, p - p_dead)."""
    p_eff = np.maximum(0.0, np.asarray(pressure_pa, dtype=float) - dead_zone_pa)
    return _like_input(p_eff, pressure_pa)


def _like_input(result, original):
    return float(result) if np.ndim(original) == 0 else result


def _first(values, mask):
    return np.asarray(values, dtype=float)[mask].ravel()[0]


def _angle_closed_form(p_eff, params):
    # Eq. (10) rewritten as n*2*C3*p / (C2 + sqrt(C2^2 - 4 C1 C3 p)): the same
    # value without the cancellation of C2 - sqrt(...) at small pressure.
    c1, c2, c3 = coefficients(params)
    root = np.sqrt(np.maximum(c2**2 - 4.0 * c1 * c3 * p_eff, 0.0))
    return params.n_bellows * 2.0 * c3 * p_eff / (c2 + root)


def angle_from_pressure(pressure_pa, params: ActuatorParameters):
    """Bending angle [rad] for pressure [Pa], eq. (10) with the dead zone.

    theta = n (C2 - sqrt(C2^2 - 4 C1 C3 p_eff)) / (2 C1), p_eff = max(0, p - p_dead).
    Raises OutOfRangeError for pressures below 0 or with p_eff above p_crit,
    and ValueError for non-finite input.
    """
    p = np.asarray(pressure_pa, dtype=float)
    bad = ~np.isfinite(p)
    if np.any(bad):
        raise ValueError(f'pressure must be finite, got {_first(p, bad)!r} Pa')
    p_max = max_command_pressure_pa(params)
    outside = (p < 0.0) | (p > p_max)
    if np.any(outside):
        raise OutOfRangeError(
            f'pressure {_first(p, outside):.6g} Pa is outside the model range '
            f'[0, {p_max:.6g}] Pa (p_crit = {critical_pressure_pa(params):.6g} Pa above '
            f'the dead zone {params.dead_zone_pa:.6g} Pa); eq. (10) has no real solution there')
    theta = _angle_closed_form(effective_pressure_pa(p, params.dead_zone_pa), params)
    return _like_input(theta, pressure_pa)


def angle_from_pressure_saturated(pressure_pa, params: ActuatorParameters) -> Saturated:
    """Like angle_from_pressure, but clips pressure to [0, p_dead + p_crit] first.

    Returns Saturated(value=angle_rad, clipped=bool mask). NaN stays NaN and is
    marked clipped. Above p_crit the angle stays at theta_crit.
    """
    p = np.asarray(pressure_pa, dtype=float)
    p_max = max_command_pressure_pa(params)
    clipped = ~((p >= 0.0) & (p <= p_max))
    p_clipped = np.clip(p, 0.0, p_max)
    theta = _angle_closed_form(effective_pressure_pa(p_clipped, params.dead_zone_pa), params)
    return Saturated(_like_input(theta, pressure_pa),
                     bool(clipped) if np.ndim(pressure_pa) == 0 else clipped)


def pressure_from_angle(angle_rad, params: ActuatorParameters):
    """Smallest pressure [Pa] that bends the actuator to angle [rad]: inverse of eq. (10).

    p_eff = theta (n C2 - C1 theta) / (n^2 C3); p = p_eff + p_dead for theta > 0
    and 0 for theta = 0. Raises OutOfRangeError outside [0, theta_crit].
    """
    theta = np.asarray(angle_rad, dtype=float)
    bad = ~np.isfinite(theta)
    if np.any(bad):
        raise ValueError(f'angle must be finite, got {_first(theta, bad)!r} rad')
    theta_max = critical_angle_rad(params)
    outside = (theta < 0.0) | (theta > theta_max)
    if np.any(outside):
        raise OutOfRangeError(
            f'angle {_first(theta, outside):.6g} rad is outside the model range '
            f'[0, {theta_max:.6g}] rad (theta_crit = n C2 / (2 C1))')
    return _like_input(_pressure_closed_form(theta, params), angle_rad)


def pressure_from_angle_saturated(angle_rad, params: ActuatorParameters) -> Saturated:
    """Like pressure_from_angle, but clips the angle to [0, theta_crit] first."""
    theta = np.asarray(angle_rad, dtype=float)
    theta_max = critical_angle_rad(params)
    clipped = ~((theta >= 0.0) & (theta <= theta_max))
    p = _pressure_closed_form(np.clip(theta, 0.0, theta_max), params)
    return Saturated(_like_input(p, angle_rad),
                     bool(clipped) if np.ndim(angle_rad) == 0 else clipped)


def _pressure_closed_form(theta, params):
    c1, c2, c3 = coefficients(params)
    n = params.n_bellows
    p_eff = theta * (n * c2 - c1 * theta) / (n**2 * c3)
    return np.where(theta > 0.0, p_eff + params.dead_zone_pa, 0.0)


def angle_slope_rad_per_pa(pressure_pa, params: ActuatorParameters):
    """Return the slope d theta / d p [rad/Pa] of eq. (10): n C3 / sqrt(C2^2 - 4 C1 C3 p_eff).

    Zero inside the dead zone (p < p_dead), the right derivative n C3 / C2 at
    p = p_dead (so p = 0 without a dead zone gives the small-signal slope, not 0);
    infinite at p_crit. Input must be in range.
    """
    angle_from_pressure(pressure_pa, params)  # range and finiteness check
    c1, c2, c3 = coefficients(params)
    p = np.asarray(pressure_pa, dtype=float)
    p_eff = effective_pressure_pa(p, params.dead_zone_pa)
    with np.errstate(divide='ignore'):
        slope = params.n_bellows * c3 / np.sqrt(np.maximum(c2**2 - 4.0 * c1 * c3 * p_eff, 0.0))
    slope = np.where(p >= params.dead_zone_pa, slope, 0.0)
    return _like_input(slope, pressure_pa)
