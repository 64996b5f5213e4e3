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

"""Closed-form bellows model, eqs. (10)-(13), and the rubber laws, eq. (1)."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from actuator_model import (TABLE1, OutOfRangeError, angle_from_pressure,
                            angle_from_pressure_saturated, angle_slope_rad_per_pa, coefficients,
                            critical_angle_rad, critical_pressure_pa, effective_pressure_pa,
                            hooke_stress_pa, max_command_pressure_pa, neo_hookean_stress_pa,
                            pressure_from_angle, pressure_from_angle_saturated)

P_CRIT = critical_pressure_pa(TABLE1)
DEAD = TABLE1.replace(dead_zone_pa=2500.0)


def test_coefficients_against_hand_computed_values():
    # By hand from Table 1: C1 = (0.925^4 - 0.325^4) mm^4 / (2 * 0.66^2 mm^2),
    # C2 = 3 (0.925^3 - 0.325^3) mm^3 / (4 * 0.66 mm),
    # C3 = 4 (0.85^3 - 0.40^3) mm^3 / (0.96e6 Pa * 0.15 mm).
    c1, c2, c3 = coefficients(TABLE1)
    assert c1 == pytest.approx(8.2752e-7, rel=1e-4)
    assert c2 == pytest.approx(8.6037e-7, rel=1e-4)
    assert c3 == pytest.approx(1.5281e-11, rel=1e-4)
    assert c1 == pytest.approx((0.925e-3**4 - 0.325e-3**4) / (2 * 0.66e-3**2), rel=1e-12)


def test_valid_range_with_table1():
    assert P_CRIT == pytest.approx(14634, abs=1.0)
    assert critical_angle_rad(TABLE1) == pytest.approx(5.718, abs=5e-4)
    assert angle_from_pressure(P_CRIT, TABLE1) == pytest.approx(critical_angle_rad(TABLE1),
                                                                 rel=1e-9)
    assert max_command_pressure_pa(DEAD) == pytest.approx(2500.0 + P_CRIT, rel=1e-12)


def test_three_rad_needs_about_11327_pa():
    assert pressure_from_angle(3.0, TABLE1) == pytest.approx(11327, abs=1.0)
    assert angle_from_pressure(pressure_from_angle(3.0, TABLE1), TABLE1) == pytest.approx(3.0)


def test_closed_form_matches_printed_eq10():
    c1, c2, c3 = coefficients(TABLE1)
    p = np.linspace(100.0, P_CRIT, 50)
    printed = TABLE1.n_bellows * (c2 - np.sqrt(c2**2 - 4 * c1 * c3 * p)) / (2 * c1)
    assert_allclose(angle_from_pressure(p, TABLE1), printed, rtol=1e-9)


def test_small_pressure_slope_is_n_c3_over_c2():
    c1, c2, c3 = coefficients(TABLE1)
    # theta/p = n C3/C2 * (1 + p / (4 p_crit) + ...): 2e-8 relative at 1 mPa.
    assert angle_from_pressure(1e-3, TABLE1) / 1e-3 == pytest.approx(
        TABLE1.n_bellows * c3 / c2, rel=1e-7)
    assert angle_slope_rad_per_pa(0.0, TABLE1) == pytest.approx(TABLE1.n_bellows * c3 / c2)


@pytest.mark.parametrize('params', [TABLE1, DEAD], ids=['no_dead_zone', 'dead_zone'])
def test_inverse_round_trip(params):
    theta = np.linspace(0.01, critical_angle_rad(params), 300)
    round_trip = angle_from_pressure(pressure_from_angle(theta, params), params)
    assert_allclose(round_trip[:-1], theta[:-1], rtol=1e-9)
    # At theta_crit dp/dtheta = 0: one rounding of p moves theta by ~sqrt(eps).
    assert round_trip[-1] == pytest.approx(theta[-1], rel=1e-7)
    p = np.linspace(params.dead_zone_pa + 1.0, max_command_pressure_pa(params), 300)
    assert_allclose(pressure_from_angle(angle_from_pressure(p, params), params), p, rtol=1e-6)


def test_monotonic_increasing_over_the_valid_range():
    p = np.linspace(0.0, P_CRIT, 10001)
    theta = angle_from_pressure(p, TABLE1)
    assert np.all(np.diff(theta) > 0)
    slope = angle_slope_rad_per_pa(p[:-1], TABLE1)
    assert np.all(slope > 0) and np.all(np.diff(slope) > 0)  # convex: stiffness drops


def test_slope_matches_finite_difference():
    p = np.array([500.0, 5000.0, 12000.0])
    h = 1e-2
    numeric = (angle_from_pressure(p + h, TABLE1) - angle_from_pressure(p - h, TABLE1)) / (2 * h)
    assert_allclose(angle_slope_rad_per_pa(p, TABLE1), numeric, rtol=1e-6)
    assert angle_slope_rad_per_pa(1000.0, DEAD) == 0.0
    assert angle_slope_rad_per_pa(2500.0, DEAD) == pytest.approx(
        angle_slope_rad_per_pa(0.0, TABLE1))


def test_scalar_and_vectorised_agree():
    p = np.linspace(0.0, max_command_pressure_pa(DEAD), 257)
    vector = angle_from_pressure(p, DEAD)
    scalar = np.array([angle_from_pressure(float(v), DEAD) for v in p])
    assert_allclose(vector, scalar, rtol=0, atol=0)
    assert isinstance(angle_from_pressure(1000.0, DEAD), float)
    grid = p[:256].reshape(16, 16)
    assert angle_from_pressure(grid, DEAD).shape == (16, 16)
    theta = np.linspace(0.0, critical_angle_rad(DEAD), 101)
    assert_allclose(pressure_from_angle(theta, DEAD),
                    [pressure_from_angle(float(t), DEAD) for t in theta], rtol=0, atol=0)


@pytest.mark.parametrize('pressure', [-1.0, P_CRIT * (1 + 1e-9) + 1e-6, 60e3])
def test_strict_angle_raises_outside_range_with_numbers(pressure):
    with pytest.raises(OutOfRangeError) as info:
        angle_from_pressure(np.array([1000.0, pressure]), TABLE1)
    assert f'{pressure:.6g}' in str(info.value) and f'{P_CRIT:.6g}' in str(info.value)
    assert isinstance(info.value, ValueError)


@pytest.mark.parametrize('theta', [-0.1, 5.8, 10.0])
def test_strict_inverse_raises_outside_range(theta):
    with pytest.raises(OutOfRangeError, match=f'{theta:.6g} rad is outside'):
        pressure_from_angle(theta, TABLE1)


@pytest.mark.parametrize('bad', [math.nan, math.inf])
def test_non_finite_input_raises(bad):
    with pytest.raises(ValueError, match='finite'):
        angle_from_pressure(bad, TABLE1)
    with pytest.raises(ValueError, match='finite'):
        pressure_from_angle(bad, TABLE1)


def test_saturating_functions_clip_and_say_so():
    p = np.array([-500.0, 0.0, 5000.0, P_CRIT, 2 * P_CRIT, np.nan])
    result = angle_from_pressure_saturated(p, TABLE1)
    assert result.clipped.tolist() == [True, False, False, False, True, True]
    assert result.value[0] == 0.0
    assert result.value[2] == pytest.approx(angle_from_pressure(5000.0, TABLE1))
    assert result.value[4] == pytest.approx(critical_angle_rad(TABLE1))
    assert np.isnan(result.value[5])
    scalar = angle_from_pressure_saturated(60e3, TABLE1)
    assert scalar.clipped is True and scalar.value == pytest.approx(critical_angle_rad(TABLE1))
    inverse = pressure_from_angle_saturated(np.array([-1.0, 3.0, 7.0]), TABLE1)
    assert inverse.clipped.tolist() == [True, False, True]
    assert_allclose(inverse.value, [0.0, pressure_from_angle(3.0, TABLE1), P_CRIT], rtol=1e-9)


def test_dead_zone():
    assert effective_pressure_pa(1000.0, 2500.0) == 0.0
    assert_allclose(effective_pressure_pa([0.0, 2500.0, 4000.0], 2500.0), [0.0, 0.0, 1500.0])
    p = np.array([0.0, 1000.0, 2500.0])
    assert_allclose(angle_from_pressure(p, DEAD), 0.0)
    shifted = np.linspace(0.0, 0.99 * P_CRIT, 50)
    assert_allclose(angle_from_pressure(shifted + 2500.0, DEAD),
                    angle_from_pressure(shifted, TABLE1), rtol=1e-10)
    # The inverse returns the smallest pressure: above the dead zone for theta > 0.
    assert pressure_from_angle(0.0, DEAD) == 0.0
    assert pressure_from_angle(1.0, DEAD) == pytest.approx(
        2500.0 + pressure_from_angle(1.0, TABLE1))


def test_neo_hookean_law_eq1():
    eps = np.array([0.0, 0.5, 1.0, -0.5])
    expected = 2.0 / 3.0 * np.array([0.0, 1.5 - 1 / 2.25, 2.0 - 0.25, 0.5 - 4.0])
    assert_allclose(neo_hookean_stress_pa(eps, 2.0), expected, rtol=1e-12)
    # Same initial slope as Hooke, softer in tension (Figure 2).
    small = 1e-6
    assert neo_hookean_stress_pa(small, 1.0) == pytest.approx(hooke_stress_pa(small, 1.0),
                                                              rel=1e-5)
    strain = np.linspace(0.01, 3.0, 100)
    assert np.all(neo_hookean_stress_pa(strain, 1.0) < hooke_stress_pa(strain, 1.0))
    assert isinstance(neo_hookean_stress_pa(0.2, 1.0), float)
    assert_allclose(hooke_stress_pa([0.1, 0.2], 5.0), [0.5, 1.0])


@pytest.mark.parametrize('bad', [-1.0, -2.0, math.nan])
def test_neo_hookean_rejects_impossible_strain(bad):
    with pytest.raises(ValueError, match='strain'):
        neo_hookean_stress_pa(np.array([0.1, bad]), 1.0)
