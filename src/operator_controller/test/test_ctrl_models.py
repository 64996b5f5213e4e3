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

"""Design models: eq. (10) in the effective-pressure domain, the Hooke stand-in, the E family."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from actuator_model import TABLE1, angle_from_pressure, coefficients, pressure_from_angle
from operator_controller import BellowsModel, HookeModel, Operators, fit_hooke_model
from operator_controller.models import make_design_model

DEAD = TABLE1.replace(dead_zone_pa=2000.0)
ANGLES = [0.0, 0.01, 0.5, 1.0, 3.0, 4.4, 5.7]


@pytest.mark.parametrize('angle', ANGLES)
def test_bellows_model_is_eq10_with_the_dead_zone(angle):
    model = BellowsModel(DEAD)
    z = model.effective_pressure_pa(angle)
    expected = float(pressure_from_angle(angle, DEAD))
    assert z + (DEAD.dead_zone_pa if angle > 0 else 0.0) == pytest.approx(expected, rel=1e-12)
    assert model.angle_rad(z) == pytest.approx(angle, rel=1e-10, abs=1e-12)
    # Z = D(N^-1(y)) - p_dead: the operators of eqs. (17)-(18).
    ops = Operators(DEAD, -1.0)
    assert z == pytest.approx(float(ops.d_op(ops.n_inv(angle))) - DEAD.dead_zone_pa,
                              rel=1e-12, abs=1e-9)


@pytest.mark.parametrize('factor', [0.8, 1.2])
@pytest.mark.parametrize('pressure', [3000.0, 9000.0, 13000.0])
def test_an_e_error_is_one_gain_in_the_z_domain(factor, pressure):
    """Z_nominal(theta_true(p)) = (p - p_dead) / alpha exactly, alpha = E_true / E_nominal."""
    true = DEAD.replace(youngs_modulus_pa=factor * DEAD.youngs_modulus_pa)
    if pressure - true.dead_zone_pa > factor * BellowsModel(DEAD).p_crit_pa:
        pytest.skip('beyond the true plant\'s critical pressure')
    theta = float(angle_from_pressure(pressure, true))
    z = BellowsModel(DEAD).effective_pressure_pa(theta)
    assert z == pytest.approx((pressure - DEAD.dead_zone_pa) / factor, rel=1e-10)


def test_clipping_at_the_ends_of_the_model():
    model = BellowsModel(DEAD)
    assert model.effective_pressure_pa(-0.3) == 0.0
    assert model.effective_pressure_pa(9.0) == pytest.approx(model.p_crit_pa)
    assert model.angle_rad(-5.0) == 0.0
    assert model.angle_rad(1e9) == pytest.approx(model.theta_crit_rad)
    assert model.reachable_angle_rad(1000.0) == 0.0  # inside the dead zone


def test_hooke_stand_in_has_eq10_slope_at_zero_and_no_critical_pressure():
    c1, c2, c3 = coefficients(DEAD)
    hooke = HookeModel(DEAD)
    # 1 Pa above the dead zone
    slope0 = (float(angle_from_pressure(DEAD.dead_zone_pa + 1.0, DEAD)))
    assert hooke.slope_rad_per_pa_value == pytest.approx(DEAD.n_bellows * c3 / c2, rel=1e-12)
    assert hooke.slope_rad_per_pa_value == pytest.approx(slope0, rel=1e-4)
    assert hooke.reachable_angle_rad(1e9) > 100.0   # no critical pressure
    for angle in (0.5, 3.0, 8.0):
        z = hooke.effective_pressure_pa(angle)
        assert hooke.angle_rad(z) == pytest.approx(angle)
        assert z == pytest.approx(angle / hooke.slope_rad_per_pa_value)


def test_fitted_hooke_is_the_least_squares_line():
    top = 15900.0
    fitted = fit_hooke_model(DEAD, top)
    p = np.linspace(0.0, top - DEAD.dead_zone_pa, 1001)
    theta = angle_from_pressure(p + DEAD.dead_zone_pa, DEAD)
    residual = theta - fitted.slope_rad_per_pa_value * p
    assert abs(np.dot(residual, p)) < 1e-9 * np.dot(theta, p)  # normal equation
    # Softer than Table 1's slope (eq. 10 is convex), stiffer than the top's secant.
    assert HookeModel(DEAD).slope_rad_per_pa_value < fitted.slope_rad_per_pa_value \
        < theta[-1] / p[-1]
    with pytest.raises(ValueError, match='above the dead zone'):
        fit_hooke_model(DEAD, 1000.0)


def test_design_model_names():
    assert make_design_model('bellows', DEAD, 15900.0).name == 'bellows'
    assert make_design_model('hooke_fit', DEAD, 15900.0).name == 'hooke'
    with pytest.raises(ValueError, match='design model must be one of'):
        make_design_model('neo', DEAD, 15900.0)
    with pytest.raises(ValueError, match='slope'):
        HookeModel(DEAD, -1.0)
    assert_allclose(BellowsModel(DEAD).reachable_angle_rad(15000.0),
                    angle_from_pressure(15000.0, DEAD), rtol=1e-12)
