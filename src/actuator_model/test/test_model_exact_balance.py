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

"""Exact moment balance, eqs. (5)-(9), against closed forms and the small-strain limit."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from actuator_model import (TABLE1, angle_from_pressure, angle_from_pressure_exact,
                            balance_residual_n_m, coefficients, critical_angle_rad,
                            critical_pressure_pa, elastic_moment_n_m,
                            neo_hookean_moment_integral, pressure_from_angle_exact,
                            pressure_moment_per_pa_m3, quadratic_angle_rad,
                            small_strain_coefficients)

P_CRIT = critical_pressure_pa(TABLE1)


def g_closed_form(a):
    # int_0^pi (1 + a s - (1 + a s)^-2) s dphi, s = sin(phi), by hand for 0 < a < 1:
    # 2 + pi a / 2 - [2/(1 - a^2) - 2 a arccos(a) / (1 - a^2)^(3/2)].
    return 2 + math.pi * a / 2 - 2 / (1 - a * a) + 2 * a * math.acos(a) / (1 - a * a)**1.5


@pytest.mark.parametrize('a', [1e-3, 0.05, 0.2, 0.5, 0.9])
def test_moment_integral_matches_hand_integration(a):
    assert neo_hookean_moment_integral(a) == pytest.approx(g_closed_form(a), rel=1e-10)


def test_moment_integral_expansions():
    # Consistent Taylor series 3 pi a / 2 - 4 a^2 + O(a^3); the paper's
    # approximations give 3 pi a / 2 - 2 a^2 instead.
    a = 1e-3
    assert neo_hookean_moment_integral(a) == pytest.approx(3 * math.pi * a / 2 - 4 * a * a,
                                                           rel=1e-5)
    assert neo_hookean_moment_integral(0.0) == 0.0
    with pytest.raises(ValueError, match='strain amplitude'):
        neo_hookean_moment_integral(-0.1)


def test_pressure_moment_matches_analytic_integral():
    inner = TABLE1.small_inner_radius_m + TABLE1.thickness_m
    expected = 2.0 / 3.0 * (TABLE1.large_inner_radius_m**3 - inner**3)
    assert pressure_moment_per_pa_m3(TABLE1) == pytest.approx(expected, rel=1e-10)


def test_elastic_moment_scales_with_e_and_t():
    m = elastic_moment_n_m(0.1, TABLE1.large_radius_m, TABLE1)
    assert elastic_moment_n_m(0.1, TABLE1.large_radius_m,
                              TABLE1.replace(youngs_modulus_pa=2 * 0.96e6)) == pytest.approx(2 * m)
    assert m > elastic_moment_n_m(0.1, TABLE1.small_radius_m, TABLE1) > 0


def test_paper_normalisation_agrees_with_eq10_at_small_pressure():
    p = np.array([1.0, 10.0, 50.0, 146.0])
    exact = angle_from_pressure_exact(p, TABLE1)
    closed = angle_from_pressure(p, TABLE1)
    # Relative difference grows linearly with p: about 6e-6 per Pa (0.09 % at 0.01 p_crit).
    rel = (closed - exact) / exact
    assert np.all(rel > 0)
    assert_allclose(rel / p, 6.2e-6, rtol=0.05)
    assert exact[0] == pytest.approx(closed[0], rel=1e-5)


def test_literal_reading_is_two_pi_below_eq10_at_small_pressure():
    ratio = angle_from_pressure(1.0, TABLE1) / angle_from_pressure_exact(1.0, TABLE1, 'literal')
    assert ratio == pytest.approx(2 * math.pi, rel=1e-4)
    # ... and it agrees with its own small-strain quadratic.
    coeffs = small_strain_coefficients(TABLE1, 'literal', 'paper')
    assert angle_from_pressure_exact(100.0, TABLE1, 'literal') == pytest.approx(
        quadratic_angle_rad(100.0, coeffs, TABLE1.n_bellows), rel=1e-4)


def test_small_strain_coefficients_relate_to_printed_ones():
    c1, c2, c3 = coefficients(TABLE1)
    paper = small_strain_coefficients(TABLE1, 'paper', 'paper')
    assert_allclose(paper, (c1 / math.pi, c2, c3), rtol=1e-12)
    consistent = small_strain_coefficients(TABLE1, 'paper', 'consistent')
    assert_allclose(consistent, (2 * c1 / math.pi, c2, c3), rtol=1e-12)
    literal = small_strain_coefficients(TABLE1, 'literal', 'paper')
    assert_allclose(literal, (c1 / math.pi, c2, c3 / (2 * math.pi)), rtol=1e-12)


def test_consistent_expansion_is_the_second_order_of_the_exact_balance():
    # Second order: the consistent quadratic's error is O(p^3) (falls 8x per halving),
    # eq. (10)'s is O(p^2) (4x).
    coeffs = small_strain_coefficients(TABLE1, 'paper', 'consistent')
    p = np.array([400.0, 200.0, 100.0])
    exact = angle_from_pressure_exact(p, TABLE1)
    err_consistent = np.abs(quadratic_angle_rad(p, coeffs, TABLE1.n_bellows) - exact)
    err_eq10 = np.abs(angle_from_pressure(p, TABLE1) - exact)
    assert_allclose(err_consistent[:-1] / err_consistent[1:], 8.0, rtol=0.1)
    assert_allclose(err_eq10[:-1] / err_eq10[1:], 4.0, rtol=0.05)


def test_solution_satisfies_the_balance():
    p = 9000.0
    theta = angle_from_pressure_exact(p, TABLE1)
    dtheta = theta / TABLE1.n_bellows
    scale = pressure_moment_per_pa_m3(TABLE1) * 2 * math.pi * p
    assert abs(balance_residual_n_m(dtheta, p, TABLE1)) < 1e-10 * scale
    assert balance_residual_n_m(0.9 * dtheta, p, TABLE1) < 0 < balance_residual_n_m(
        1.1 * dtheta, p, TABLE1)


def test_exact_balance_exists_beyond_p_crit_and_eq10_overshoots():
    p = np.linspace(0.0, 3 * P_CRIT, 61)
    theta = angle_from_pressure_exact(p, TABLE1)
    assert np.all(np.isfinite(theta)) and np.all(np.diff(theta) > 0)
    # At p_crit eq. (10) gives theta_crit = 5.718 rad; the exact balance about 3.36 rad.
    assert angle_from_pressure_exact(P_CRIT, TABLE1) == pytest.approx(3.3586, abs=1e-3)
    inside = p[1:20]  # below p_crit (p[20] is p_crit up to rounding)
    assert np.all(angle_from_pressure(inside, TABLE1) > angle_from_pressure_exact(inside, TABLE1))
    # It passes theta_crit only well above p_crit (no critical pressure).
    assert angle_from_pressure_exact(1.5 * P_CRIT, TABLE1) < critical_angle_rad(TABLE1)
    assert angle_from_pressure_exact(2.0 * P_CRIT, TABLE1) > critical_angle_rad(TABLE1)


def test_exact_inverse_round_trip_and_dead_zone():
    params = TABLE1.replace(dead_zone_pa=1500.0)
    p = np.array([0.0, 1000.0, 1500.0, 4000.0, 12000.0, 30000.0])
    theta = angle_from_pressure_exact(p, params)
    assert_allclose(theta[:3], 0.0)
    assert_allclose(theta[3:], angle_from_pressure_exact(p[3:] - 1500.0, TABLE1), rtol=1e-12)
    assert_allclose(pressure_from_angle_exact(theta[3:], params), p[3:], rtol=1e-9)
    assert pressure_from_angle_exact(0.0, params) == 0.0


def test_exact_scalar_and_vectorised_agree():
    p = np.array([[100.0, 5000.0], [5000.0, 14000.0]])
    theta = angle_from_pressure_exact(p, TABLE1)
    assert theta.shape == (2, 2)
    assert theta[0, 1] == theta[1, 0]
    assert isinstance(angle_from_pressure_exact(5000.0, TABLE1), float)
    assert theta[1, 1] == angle_from_pressure_exact(14000.0, TABLE1)


@pytest.mark.parametrize('bad', [-1.0, math.nan, math.inf])
def test_exact_rejects_bad_pressure(bad):
    with pytest.raises(ValueError, match='pressure must be finite and >= 0'):
        angle_from_pressure_exact([1.0, bad], TABLE1)
    with pytest.raises(ValueError, match='angle must be finite and >= 0'):
        pressure_from_angle_exact(bad, TABLE1)


@pytest.mark.parametrize('normalisation', ['paperish', 0.0, -1.0, math.nan])
def test_bad_normalisation_raises(normalisation):
    with pytest.raises(ValueError, match='normalisation'):
        angle_from_pressure_exact(100.0, TABLE1, normalisation)
