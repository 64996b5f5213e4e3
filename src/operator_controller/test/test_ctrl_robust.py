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

"""Lipschitz estimates of eqs. (15)-(16): analytic cases, model based and from records."""

import numpy as np
import pytest

from actuator_model import TABLE1, angle_from_pressure
from operator_controller import Operators, deadbeat_k_m2_per_pa
from operator_controller.robust import (lipschitz_for_plant, lipschitz_from_signals,
                                        lipschitz_norm, robustness_operator)

DEAD = TABLE1.replace(dead_zone_pa=2000.0)
OPS = Operators(DEAD, 0.6 * deadbeat_k_m2_per_pa(DEAD, 3.0))


@pytest.mark.parametrize('a, b', [(1.0, 2.0), (3.0, 0.5)])
def test_lipschitz_of_a_parabola_is_its_largest_slope(a, b):
    x = np.linspace(0.0, b, 4001)
    assert lipschitz_norm(a * x**2, x) == pytest.approx(2 * a * b, rel=1e-3)


def test_lipschitz_of_a_kink_and_of_shuffled_points():
    x = np.random.default_rng(3).uniform(-1, 1, 3000)
    assert lipschitz_norm(np.abs(x - 0.2) * 3.0, x) == pytest.approx(3.0, rel=1e-6)
    with pytest.raises(ValueError):
        lipschitz_norm([1.0], [1.0])


def test_no_deviation_gives_zero():
    assert lipschitz_for_plant(OPS, DEAD) == pytest.approx(0.0, abs=1e-9)


def test_analytic_case_slope_of_q_for_a_stiffer_plant():
    """Q(w) = A(P~(D(w))) - A(N(w)); its derivative from the chain rule, by hand.

    A'(y) = -2 C1 - K p'(y); dP~/dp = true slope; D'(w); N'(w) = -1/(2 C1).
    """
    true = DEAD.replace(youngs_modulus_pa=1.2 * TABLE1.youngs_modulus_pa)
    w = OPS.n_inv(np.linspace(0.05, 3.0, 400))
    p = OPS.d_op(w)
    y_true = angle_from_pressure(p, true)
    c1, c2, c3, n = OPS.c1_m2, OPS.c2_m2, OPS.c3_m2_per_pa, OPS.n
    k = OPS.k_m2_per_pa

    def a_prime(y):
        return -2 * c1 - k * (n * c2 - 2 * c1 * y) / (n**2 * c3)

    e_true = true.youngs_modulus_pa / TABLE1.youngs_modulus_pa
    slope_true = n * (c3 / e_true) / np.sqrt(c2**2 - 4 * c1 * (c3 / e_true) * (p - 2000.0))
    dq = a_prime(y_true) * slope_true * OPS.d_prime(w) - a_prime(OPS.n_op(w)) * (-1 / (2 * c1))
    expected = float(np.max(np.abs(dq)))
    assert lipschitz_for_plant(OPS, true, (0.05, 3.0), 4001) == pytest.approx(expected, rel=2e-3)


def test_norm_grows_with_the_deviation():
    e0 = TABLE1.youngs_modulus_pa
    values = [lipschitz_for_plant(OPS, DEAD.replace(youngs_modulus_pa=f * e0), (0.0, 3.0))
              for f in (1.05, 1.1, 1.2)]
    assert values[0] < values[1] < values[2] < 1.0


def test_from_signals_matches_the_model_for_quasi_static_records():
    true = DEAD.replace(youngs_modulus_pa=1.2 * TABLE1.youngs_modulus_pa)
    u = np.linspace(0.0, OPS.d_op(OPS.n_inv(3.0)), 300)
    y = angle_from_pressure(u, true)
    estimate = lipschitz_from_signals(u, y, OPS, min_dw_fraction=0.0)
    model = lipschitz_for_plant(OPS, true, (float(OPS.n_op(estimate.w_m2.max())), 3.0), 4001)
    assert estimate.norm == pytest.approx(model, rel=0.02)
    assert np.all(np.diff(estimate.running_norm[np.isfinite(estimate.running_norm)]) >= 0)
    q = robustness_operator(OPS, true, estimate.w_m2[u > 2000.0])
    np.testing.assert_allclose(q, estimate.q_m2[u > 2000.0], rtol=1e-9, atol=1e-15)
