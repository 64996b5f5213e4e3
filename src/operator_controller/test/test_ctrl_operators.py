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

"""Operators of eqs. (17)-(20): inverses, the Bezout identity, the printed typo, contraction."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from actuator_model import TABLE1, OutOfRangeError, angle_from_pressure, pressure_from_angle
from operator_controller import Operators, deadbeat_k_m2_per_pa, stable_angle_range_rad

DEAD = TABLE1.replace(dead_zone_pa=2000.0)
K_SHIPPED = 0.6 * deadbeat_k_m2_per_pa(DEAD, 3.0)


def _w_grid(ops, count=2001):
    return np.linspace(0.0, ops.w_max_m2, count)


@pytest.mark.parametrize('actuator', [TABLE1, DEAD, TABLE1.replace(youngs_modulus_pa=1.3e6)])
@pytest.mark.parametrize('k', [K_SHIPPED, -1e-9, 1.0, 6e-4])
def test_bezout_identity_holds_to_round_off(actuator, k):
    ops = Operators(actuator, k)
    w = _w_grid(ops)
    # A from its expanded polynomial, D from its own formula: independent paths.
    lhs = ops.a_op(ops.n_op(w)) + ops.b_op(ops.d_op(w))
    scale = max(ops.w_max_m2, float(np.max(np.abs(ops.b_op(ops.d_op(w))))))
    assert np.max(np.abs(lhs - w)) <= 1e-12 * scale


def test_printed_eq20_violates_bezout_identity():
    ops = Operators(DEAD.replace(dead_zone_pa=0.0), K_SHIPPED)
    w = _w_grid(ops)
    printed = ops.printed_a_m2(ops.n_op(w)) + ops.b_op(ops.d_op(w))
    # Off by a sizeable fraction of the whole w range, not round-off.
    assert np.max(np.abs(printed - w)) > 0.1 * ops.w_max_m2
    # The corrected expansion equals (I - B D) N^-1 composed operator by operator.
    y = np.linspace(0.0, ops.theta_crit_rad, 101)
    composed = ops.n_inv(y) - ops.b_op(ops.d_op(ops.n_inv(y)))
    assert_allclose(ops.a_op(y), composed, rtol=0, atol=1e-12 * ops.w_max_m2)


@pytest.mark.parametrize('actuator', [TABLE1, DEAD])
def test_inverse_pairs(actuator):
    ops = Operators(actuator, K_SHIPPED)
    w = _w_grid(ops, 501)
    assert_allclose(ops.n_inv(ops.n_op(w)), w, rtol=0, atol=1e-15 * ops.w_max_m2 * 10)
    # Near w = 0 the square root of eq. (18) turns round-off eps into sqrt(eps).
    assert_allclose(ops.d_inv(ops.d_op(w)), w, rtol=1e-9, atol=3e-8 * ops.w_max_m2)
    u = np.linspace(actuator.dead_zone_pa, actuator.dead_zone_pa + ops.p_crit_pa, 501)
    assert_allclose(ops.d_op(ops.d_inv(u)), u, rtol=1e-9)
    assert_allclose(ops.b_inv(ops.b_op(u)), u, rtol=1e-15)


def test_factorisation_is_the_model_and_dead_zone_included():
    ops = Operators(DEAD, K_SHIPPED)
    u = np.linspace(0.0, DEAD.dead_zone_pa + ops.p_crit_pa, 301)
    assert_allclose(ops.n_op(ops.d_inv(u)), angle_from_pressure(u, DEAD), rtol=1e-9, atol=1e-12)
    y = np.linspace(1e-3, ops.theta_crit_rad, 301)
    assert_allclose(ops.model_pressure_pa(y), pressure_from_angle(y, DEAD), rtol=1e-9)
    assert ops.model_pressure_pa(0.0) == pytest.approx(DEAD.dead_zone_pa)


def test_d_inv_refuses_pressure_above_critical():
    ops = Operators(DEAD, K_SHIPPED)
    with pytest.raises(OutOfRangeError, match='p_dead \\+ p_crit'):
        ops.d_inv(DEAD.dead_zone_pa + 1.01 * ops.p_crit_pa)
    with pytest.raises(ValueError, match='finite'):
        ops.d_inv(float('nan'))


@pytest.mark.parametrize('k', [0.0, float('nan')])
def test_k_must_be_finite_nonzero(k):
    with pytest.raises(ValueError, match='K must be'):
        Operators(TABLE1, k)


def _static_inner_loop(ops, target_rad, u0_pa, steps):
    """u_k+1 = B^-1(r~ - A(P(u_k))) with a memoryless plant P = N D^-1 (one sample delay)."""
    r_tilde = ops.n_inv(target_rad)
    u = [u0_pa]
    for _ in range(steps):
        y = ops.n_op(ops.d_inv(u[-1]))
        u.append(ops.b_inv(r_tilde - ops.a_op(y)))
    return np.asarray(u)


@pytest.mark.parametrize('ratio', [0.6, 0.8, 1.5, 3.0])
def test_sampled_inner_loop_contracts_as_derived(ratio):
    ops = Operators(DEAD, ratio * deadbeat_k_m2_per_pa(DEAD, 3.0))
    u_star = float(pressure_from_angle(3.0, DEAD))
    u = _static_inner_loop(ops, 3.0, u_star + 5.0, 4)
    measured = (u[2:] - u_star) / (u[1:-1] - u_star)
    predicted = ops.inner_loop_gain(3.0)
    assert predicted == pytest.approx(1.0 - 1.0 / ratio)
    assert_allclose(measured, predicted, rtol=2e-3, atol=2e-3)


def test_positive_k_of_the_paper_does_not_contract():
    for k in (1.0, 6e-4):
        ops = Operators(DEAD, k)
        gain = ops.inner_loop_gain(3.0)
        assert gain > 1.0 and gain - 1.0 < 1e-5  # diverges, and almost does not move
        assert stable_angle_range_rad(DEAD, k) is None


def test_stable_angle_range_matches_the_gain():
    k = 0.6 * deadbeat_k_m2_per_pa(DEAD, 3.0)
    low, high = stable_angle_range_rad(DEAD, k)
    ops = Operators(DEAD, k)
    assert low == 0.0 and 3.0 < high < ops.theta_crit_rad
    assert abs(ops.inner_loop_gain(high - 1e-6)) < 1.0 < abs(ops.inner_loop_gain(high + 1e-3))
