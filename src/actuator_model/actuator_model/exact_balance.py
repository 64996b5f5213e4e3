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

"""Exact moment balance of one bellow unit, eqs. (5)-(9), solved numerically.

The closed form, eq. (10), comes from eqs. (5)-(9) after expanding the
neo-Hookean moment to second order in the strain (docs/model.md derives it).
This module keeps the full neo-Hookean law: the elastic moments are
quadratures over phi (scipy.integrate.quad), the pressure moment a double
quadrature over phi and r (scipy.integrate.dblquad), and the unit angle
Delta theta is the root (scipy.optimize.brentq) of

    M2(Delta theta) - M1(Delta theta) = k_p * M_p(p),                (8)

with M_i = E/3 * R_i^2 t * g(R_i Delta theta / (2 l)) from eqs. (3)-(6), (9),
g(a) = int_0^pi [1 + a sin(phi) - (1 + a sin(phi))^-2] sin(phi) dphi, and
M_p = p * int_0^pi int_{r1+t}^{r2} r^2 sin(phi) dr dphi = 2/3 p (r2^3 - (r1+t)^3).

Eq. (8) is printed as M1 = Mp + M2; with R2 > R1 that gives a negative angle
for a positive pressure, so the pressure moment must balance M2 - M1.

Normalisation k_p: eqs. (5)-(9) read literally (k_p = 1) give, to first order,
an angle 2*pi times smaller than eq. (10) with the printed C2 and C3 (the
printed C2 lacks a factor pi and C3 carries 4 where the integrals give 2; C1
comes out as printed). `normalisation='paper'` uses k_p = 2*pi, which is the
same as the literal balance with E replaced by E/(2 pi): then the exact
balance and eq. (10) have the same slope at p = 0 and differ only through the
small-strain approximations, which is the comparison docs/model.md makes.

The neo-Hookean moment grows without bound (g(a) ~ pi a / 2 for large a), so
the exact balance has exactly one solution for every p >= 0: it has no
critical pressure. p_crit of eq. (10) is an artefact of truncating the
moment at second order in the strain.
"""

import math
from typing import NamedTuple

import numpy as np

from .bellows import effective_pressure_pa
from .parameters import ActuatorParameters

#: Pressure-moment factor k_p of each normalisation (see the module docstring).
NORMALISATIONS = {'literal': 1.0, 'paper': 2.0 * math.pi}

_QUAD_OPTIONS = {'epsabs': 0.0, 'epsrel': 1e-12, 'limit': 200}


class SmallStrainCoefficients(NamedTuple):
    """Coefficients of c1 dth^2 - c2 dth + c3 p = 0 from expanding eq. (8) [m^2, m^2, m^2/Pa]."""

    c1_m2: float
    c2_m2: float
    c3_m2_per_pa: float


def _pressure_factor(normalisation) -> float:
    if isinstance(normalisation, str):
        try:
            return NORMALISATIONS[normalisation]
        except KeyError:
            raise ValueError(f'normalisation must be one of {sorted(NORMALISATIONS)} or a '
                             f'positive number, got {normalisation!r}') from None
    factor = float(normalisation)
    if not (math.isfinite(factor) and factor > 0.0):
        raise ValueError(f'normalisation factor must be finite and > 0, got {normalisation!r}')
    return factor


def neo_hookean_moment_integral(strain_amplitude: float) -> float:
    """g(a) = int_0^pi [1 + a sin(phi) - (1 + a sin(phi))^-2] sin(phi) dphi (dimensionless).

    The phi part of eqs. (5)/(6) inserted in (9), by quadrature. a >= 0 is the
    strain at the top of the section (phi = pi/2), eqs. (3)/(4).
    """
    from scipy.integrate import quad  # scipy loads on first use: nodes import this package
    a = float(strain_amplitude)
    if not (math.isfinite(a) and a >= 0.0):
        raise ValueError(f'strain amplitude must be finite and >= 0, got {strain_amplitude!r}')

    def integrand(phi):
        stretch = 1.0 + a * math.sin(phi)
        return (stretch - 1.0 / stretch**2) * math.sin(phi)

    return quad(integrand, 0.0, math.pi, **_QUAD_OPTIONS)[0]


def elastic_moment_n_m(unit_angle_rad: float, radius_m: float,
                       params: ActuatorParameters) -> float:
    """Elastic moment [N m] of the wall at representative radius R, eqs. (3)-(6), (9).

    M = int_0^pi (E/3)(1 + eps sin(phi) - (1 + eps sin(phi))^-2) R t dphi * R sin(phi),
    eps = R Delta theta / (2 l).
    """
    strain = radius_m * unit_angle_rad / (2.0 * params.unit_length_m)
    return (params.youngs_modulus_pa / 3.0 * radius_m**2 * params.thickness_m
            * neo_hookean_moment_integral(strain))


def pressure_moment_per_pa_m3(params: ActuatorParameters) -> float:
    """M_p / p [N m / Pa = m^3]: int_0^pi int_{r1+t}^{r2} r sin(phi) * r dr dphi, eqs. (7), (9)."""
    from scipy.integrate import dblquad
    inner_m = params.small_inner_radius_m + params.thickness_m
    value, _ = dblquad(lambda r, phi: r * r * math.sin(phi), 0.0, math.pi,
                       inner_m, params.large_inner_radius_m, epsabs=0.0, epsrel=1e-12)
    return value


def balance_residual_n_m(unit_angle_rad: float, pressure_pa: float, params: ActuatorParameters,
                         normalisation='paper') -> float:
    """M2 - M1 - k_p M_p [N m] of eq. (8) for one bellow unit (zero at the solution)."""
    k_p = _pressure_factor(normalisation)
    return (elastic_moment_n_m(unit_angle_rad, params.large_radius_m, params)
            - elastic_moment_n_m(unit_angle_rad, params.small_radius_m, params)
            - k_p * pressure_moment_per_pa_m3(params) * pressure_pa)


def _unit_angle(p_eff, params, k_p, mp_per_pa):
    from scipy.optimize import brentq
    if p_eff == 0.0:
        return 0.0
    target = k_p * mp_per_pa * p_eff

    def residual(dtheta):
        return (elastic_moment_n_m(dtheta, params.large_radius_m, params)
                - elastic_moment_n_m(dtheta, params.small_radius_m, params) - target)

    # Bracket from the linear (small-strain) estimate; M2 - M1 rises at least
    # linearly, so doubling always reaches a sign change.
    slope = (params.youngs_modulus_pa * params.thickness_m * math.pi / 4.0
             * (params.large_radius_m**3 - params.small_radius_m**3) / params.unit_length_m)
    high = target / slope
    for _ in range(200):
        if residual(high) > 0.0:
            break
        high *= 2.0
    else:  # pragma: no cover - unreachable for valid parameters
        raise RuntimeError(f'no bracket for the moment balance at p = {p_eff} Pa')
    return brentq(residual, 0.0, high, xtol=1e-15, rtol=1e-13, maxiter=200)


def angle_from_pressure_exact(pressure_pa, params: ActuatorParameters, normalisation='paper'):
    """Bending angle [rad] from the exact moment balance, eqs. (5)-(9), with the dead zone.

    theta = n * Delta theta, Delta theta the root of M2 - M1 = k_p M_p(p_eff),
    p_eff = max(0, p - p_dead). Defined for every finite p >= 0 (no critical
    pressure). Vectorised by a loop over the distinct pressures (each a root
    search over quadratures: about 0.15 ms per pressure). Raises ValueError for
    negative or non-finite pressures.
    """
    k_p = _pressure_factor(normalisation)
    p = np.asarray(pressure_pa, dtype=float)
    bad = ~np.isfinite(p) | (p < 0.0)
    if np.any(bad):
        raise ValueError(f'pressure must be finite and >= 0 Pa, got {p[bad].ravel()[0]!r} Pa')
    p_eff = np.asarray(effective_pressure_pa(p, params.dead_zone_pa), dtype=float)
    mp_per_pa = pressure_moment_per_pa_m3(params)
    unique, inverse = np.unique(p_eff, return_inverse=True)
    unit = np.array([_unit_angle(float(v), params, k_p, mp_per_pa) for v in unique])
    theta = params.n_bellows * unit[inverse].reshape(p.shape)
    return float(theta) if np.ndim(pressure_pa) == 0 else theta


def pressure_from_angle_exact(angle_rad, params: ActuatorParameters, normalisation='paper'):
    """Smallest pressure [Pa] for angle [rad] in the exact balance.

    p = (M2 - M1) / (k_p M_p / p) + p_dead, eq. (8) solved for p.

    Explicit (no root search). 0 for theta = 0. Raises
    ValueError for negative or non-finite angles.
    """
    k_p = _pressure_factor(normalisation)
    theta = np.asarray(angle_rad, dtype=float)
    bad = ~np.isfinite(theta) | (theta < 0.0)
    if np.any(bad):
        raise ValueError(f'angle must be finite and >= 0 rad, got {theta[bad].ravel()[0]!r} rad')
    mp_per_pa = pressure_moment_per_pa_m3(params)

    def one(th):
        if th == 0.0:
            return 0.0
        dtheta = th / params.n_bellows
        moment = (elastic_moment_n_m(dtheta, params.large_radius_m, params)
                  - elastic_moment_n_m(dtheta, params.small_radius_m, params))
        return moment / (k_p * mp_per_pa) + params.dead_zone_pa

    result = np.array([one(float(v)) for v in theta.ravel()]).reshape(theta.shape)
    return float(result) if np.ndim(angle_rad) == 0 else result


def small_strain_coefficients(params: ActuatorParameters, normalisation='paper',
                              expansion='paper') -> SmallStrainCoefficients:
    """Quadratic c1 dth^2 - c2 dth + c3 p = 0 that eq. (8) becomes for small strain.

    expansion='paper' uses the paper's approximations (1 - a^2 ~ 1, atan a ~ a),
    g(a) ~ 3 pi a / 2 - 2 a^2; 'consistent' the second-order Taylor series,
    g(a) ~ 3 pi a / 2 - 4 a^2. Scaled so that c2 is the printed C2 of eq. (12):
    with normalisation='paper' and expansion='paper' this gives
    (C1 / pi, C2, C3) against the printed (C1, C2, C3) of eqs. (11)-(13).
    """
    k_p = _pressure_factor(normalisation)
    try:
        q = {'paper': 2.0, 'consistent': 4.0}[expansion]
    except KeyError:
        raise ValueError(f"expansion must be 'paper' or 'consistent', got {expansion!r}") from None
    l_m, t_m = params.unit_length_m, params.thickness_m
    d_r3 = params.large_radius_m**3 - params.small_radius_m**3
    d_r4 = params.large_radius_m**4 - params.small_radius_m**4
    d_in3 = params.large_inner_radius_m**3 - (params.small_inner_radius_m + t_m)**3
    # (E t / 3)[(3 pi / 2) d_r3 dth / (2 l) - q d_r4 dth^2 / (4 l^2)] = k_p (2/3) d_in3 p,
    # divided by pi E t / 3 so that the linear coefficient is the printed C2.
    c1 = q * d_r4 / (4.0 * l_m**2) / math.pi
    c2 = 3.0 * d_r3 / (4.0 * l_m)
    c3 = 2.0 * k_p * d_in3 / (params.youngs_modulus_pa * t_m) / math.pi
    return SmallStrainCoefficients(c1, c2, c3)


def quadratic_angle_rad(pressure_pa, coeffs: SmallStrainCoefficients, n_bellows: int):
    """Return theta = n (c2 - sqrt(c2^2 - 4 c1 c3 p)) / (2 c1) [rad], the form of eq. (10).

    NaN where the root is imaginary (beyond that quadratic's critical pressure).
    """
    c1, c2, c3 = coeffs
    p = np.asarray(pressure_pa, dtype=float)
    disc = c2**2 - 4.0 * c1 * c3 * p
    with np.errstate(invalid='ignore'):
        theta = np.where(disc >= 0.0,
                         n_bellows * 2.0 * c3 * p / (c2 + np.sqrt(np.maximum(disc, 0.0))), np.nan)
    return float(theta) if np.ndim(pressure_pa) == 0 else theta
