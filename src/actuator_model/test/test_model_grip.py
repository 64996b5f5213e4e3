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

"""Grip force from the moment balance: geometry, balance, estimate, sensitivity, range."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from actuator_model import (TABLE1, angle_from_pressure, critical_angle_rad,
                            critical_pressure_pa, pressure_from_angle_exact)
from actuator_model import exact_balance
from actuator_model.grip import (DiscObject, arc_point_dtheta_m, arc_point_m,
                                 closest_arc_length_m, contact_angle_rad, contact_geometry,
                                 contact_moment_n_m, force_from_moment_n,
                                 free_effective_pressure_pa,
                                 free_effective_pressure_slope_pa_per_rad, head_on_disc,
                                 pressure_for_tip_force_pa, pressure_moment_per_pa_m3,
                                 tip_force_estimate_n, tip_force_range_n, tip_force_sensitivity,
                                 tip_motion_m_per_rad, tip_motion_slope_m_per_rad2)

L = TABLE1.length_m
DEAD = TABLE1.replace(dead_zone_pa=2000.0)


def test_pressure_moment_is_the_literal_double_integral():
    assert pressure_moment_per_pa_m3(TABLE1) == pytest.approx(
        exact_balance.pressure_moment_per_pa_m3(TABLE1), rel=1e-10)


@pytest.mark.parametrize('theta', [0.1, 1.0, 3.0, 5.5])
def test_free_pressure_inverts_eq10(theta):
    p_eff = free_effective_pressure_pa(theta, TABLE1)
    assert angle_from_pressure(p_eff, TABLE1) == pytest.approx(theta, rel=1e-9)


def test_free_pressure_exact_law_and_clipping():
    assert free_effective_pressure_pa(2.0, DEAD, 'exact') == pytest.approx(
        pressure_from_angle_exact(2.0, TABLE1), rel=1e-12)
    # beyond theta_crit eq. (10)'s parabola turns down: clipped to p_crit
    assert free_effective_pressure_pa(critical_angle_rad(TABLE1) + 1.0, TABLE1) == pytest.approx(
        critical_pressure_pa(TABLE1), rel=1e-12)
    with pytest.raises(ValueError, match='law'):
        free_effective_pressure_pa(1.0, TABLE1, 'hooke')
    with pytest.raises(ValueError, match='finite'):
        free_effective_pressure_pa(math.nan, TABLE1)


@pytest.mark.parametrize('law', ['bellows', 'exact'])
@pytest.mark.parametrize('theta', [0.3, 1.5, 3.0])
def test_no_force_on_the_free_curve(law, theta):
    p = DEAD.dead_zone_pa + free_effective_pressure_pa(theta, DEAD, law)
    assert abs(tip_force_estimate_n(p, theta, DEAD, law)) < 1e-15
    # 100 Pa above the free curve: G 100 / h
    expected = pressure_moment_per_pa_m3(DEAD) * 100.0 / tip_motion_m_per_rad(theta, L)
    assert tip_force_estimate_n(p + 100.0, theta, DEAD, law) == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize('law', ['bellows', 'exact'])
@pytest.mark.parametrize('force_n', [1e-5, 2e-4, 1e-3])
def test_estimate_inverts_the_pressure_for_a_force(law, force_n):
    p = pressure_for_tip_force_pa(force_n, 2.0, DEAD, law)
    assert tip_force_estimate_n(p, 2.0, DEAD, law) == pytest.approx(force_n, rel=1e-10)


@pytest.mark.parametrize('theta', [1e-6, 5e-5, 2e-4, 0.5, 2.0, 4.0, 6.0])
@pytest.mark.parametrize('s_fraction', [0.3, 1.0])
def test_arc_derivative_is_the_finite_difference(theta, s_fraction):
    s, step = s_fraction * L, 1e-7
    numeric = [(a - b) / (2 * step) for a, b in zip(arc_point_m(s, theta + step, L),
                                                   arc_point_m(s, theta - step, L))]
    # rounding: eps L / step
    assert_allclose(arc_point_dtheta_m(s, theta, L), numeric, rtol=1e-6, atol=2e-11)


def test_straight_limits():
    assert arc_point_m(L, 0.0, L) == (L, 0.0)
    assert tip_motion_m_per_rad(0.0, L) == pytest.approx(L / 2, rel=1e-12)
    # a full circle: the tip is back at the base
    assert_allclose(arc_point_m(L, 2 * math.pi, L), (0.0, 0.0), atol=1e-15)


@pytest.mark.parametrize('theta', [0.0, 0.005, 0.02, 1.0, 3.0, 5.0])
def test_tip_motion_slope_is_the_finite_difference(theta):
    step = 1e-4  # |T'| carries ~1e-16 absolute rounding of 1 - cos u: a small step amplifies it
    numeric = (tip_motion_m_per_rad(theta + step, L)
               - tip_motion_m_per_rad(theta - step, L)) / (2 * step)
    assert tip_motion_slope_m_per_rad2(theta, L) == pytest.approx(numeric, rel=1e-5, abs=1e-11)


def _random_discs(count, seed=3):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        yield (DiscObject(float(rng.uniform(-0.5, 1.2) * L), float(rng.uniform(-0.3, 1.0) * L),
                          float(rng.uniform(0.02, 0.3) * L)), float(rng.uniform(0.0, 6.2)))


def test_closest_point_against_brute_force():
    s_grid = np.linspace(0.0, L, 20001)
    for obj, theta in _random_discs(200):
        # The arc in closed form on the whole grid at once (x = (L/theta) sin(theta s/L),
        # y = (L/theta)(1 - cos(theta s/L))), checked against arc_point_m on a few points.
        xs = L / theta * np.sin(theta * s_grid / L)
        ys = L / theta * (1.0 - np.cos(theta * s_grid / L))
        for k in (0, 7919, 20000):
            assert (xs[k], ys[k]) == pytest.approx(arc_point_m(s_grid[k], theta, L), abs=1e-15)
        d = np.hypot(xs - obj.centre_along_m, ys - obj.centre_lateral_m)
        s_star = closest_arc_length_m(theta, L, obj)
        x, y = arc_point_m(s_star, theta, L)
        assert math.hypot(x - obj.centre_along_m, y - obj.centre_lateral_m) <= d.min() + 1e-12


def test_lever_arm_is_minus_the_gap_slope():
    # envelope theorem: d gap / d theta = n . dx(s*)/dtheta = -h, for tip and body contacts
    cases = [(head_on_disc(2.0, 1e-3, L), 2.0), (DiscObject(0.4 * L, 0.35 * L, 0.1 * L), 2.5)]
    for obj, theta in cases:
        step = 1e-7
        slope = (contact_geometry(theta + step, L, obj).gap_m
                 - contact_geometry(theta - step, L, obj).gap_m) / (2 * step)
        assert contact_geometry(theta, L, obj).lever_arm_m == pytest.approx(-slope, rel=1e-6)
    # the second case is a contact along the body, not at the tip
    assert contact_geometry(2.5, L, cases[1][0]).arc_length_m < 0.9 * L


@pytest.mark.parametrize('obj_theta', [(head_on_disc(1.2, 1e-3, L), 1.2),
                                       (DiscObject(0.4 * L, 0.35 * L, 0.1 * L), 2.5)])
def test_lever_arm_is_the_moment_averaged_over_the_body(obj_theta):
    # Constant curvature: h F = (1/L) int_0^s* (x_c - x(s)) x F ds for a unit force -n.
    obj, theta = obj_theta
    geometry = contact_geometry(theta, L, obj)
    xc, yc = arc_point_m(geometry.arc_length_m, theta, L)
    fx, fy = -geometry.normal[0], -geometry.normal[1]    # the force ON the object
    s = np.linspace(0.0, geometry.arc_length_m, 4001)
    xs, ys = np.array([arc_point_m(v, theta, L) for v in s]).T
    moment = (xc - xs) * fy - (yc - ys) * fx             # z-component of r x F
    average = np.trapezoid(moment, s) / L
    assert average == pytest.approx(geometry.lever_arm_m, rel=1e-6)


def test_head_on_disc_and_contact_angle():
    for theta in (0.5, 2.0, 4.5):
        obj = head_on_disc(theta, 0.8e-3, L)
        assert contact_angle_rad(L, obj, 2 * math.pi) == pytest.approx(theta, abs=1e-9)
        geometry = contact_geometry(theta, L, obj)
        assert geometry.lever_arm_m == pytest.approx(tip_motion_m_per_rad(theta, L), rel=1e-9)
    assert contact_angle_rad(L, DiscObject(-0.01, -0.01, 1e-3), 2 * math.pi) is None
    with pytest.raises(ValueError, match='overlaps'):
        contact_angle_rad(L, DiscObject(0.5 * L, 0.0, 1e-3), 1.0)


@pytest.mark.parametrize('kwargs, match', [
    (dict(centre_along_m=math.nan, centre_lateral_m=0.0, radius_m=1e-3), 'centre_along_m'),
    (dict(centre_along_m=0.0, centre_lateral_m=0.0, radius_m=0.0), 'radius_m'),
    (dict(centre_along_m=0.0, centre_lateral_m=True, radius_m=1e-3), 'centre_lateral_m'),
    (dict(centre_along_m=0.0, centre_lateral_m=0.0, radius_m=1e-3, stiffness_n_per_m=-1.0),
     'stiffness'),
    (dict(centre_along_m=0.0, centre_lateral_m=0.0, radius_m=1e-3, stiffness_n_per_m=math.nan),
     'stiffness'),
])
def test_disc_validation(kwargs, match):
    with pytest.raises(ValueError, match=match):
        DiscObject(**kwargs)


def test_force_from_moment_needs_a_pressing_contact():
    assert force_from_moment_n(1e-6, 2e-3) == pytest.approx(5e-4)
    with pytest.raises(ValueError, match='lever arm'):
        force_from_moment_n(1e-6, 0.0)


@pytest.mark.parametrize('law', ['bellows', 'exact'])
@pytest.mark.parametrize('theta', [0.8, 2.0, 3.5])
def test_sensitivity_matches_finite_differences(law, theta):
    params = DEAD
    p = pressure_for_tip_force_pa(3e-4, theta, params, law)
    sens = tip_force_sensitivity(p, theta, params, law)
    assert sens.force_n == pytest.approx(3e-4, rel=1e-9)

    def f(e=params.youngs_modulus_pa, dead=params.dead_zone_pa, th=theta, pressure=p):
        return tip_force_estimate_n(pressure, th,
                                    params.replace(youngs_modulus_pa=e, dead_zone_pa=dead), law)

    e, dead = params.youngs_modulus_pa, params.dead_zone_pa
    checks = [(sens.per_youngs_modulus_n_per_pa, (f(e=e * 1.0001) - f(e=e * 0.9999)) / (2e-4 * e)),
              (sens.per_dead_zone_n_per_pa, (f(dead=dead + 1.0) - f(dead=dead - 1.0)) / 2.0),
              (sens.per_angle_n_per_rad, (f(th=theta + 1e-4) - f(th=theta - 1e-4)) / 2e-4),
              (sens.per_pressure_n_per_pa, (f(pressure=p + 1.0) - f(pressure=p - 1.0)) / 2.0)]
    for analytic, numeric in checks:
        assert analytic == pytest.approx(numeric, rel=2e-4)
    # the E error is an absolute one, proportional to the free pressure of the contact angle
    e_error = f(e=1.2 * e) - f()
    assert e_error == pytest.approx(
        -0.2 * pressure_moment_per_pa_m3(params) * free_effective_pressure_pa(theta, params, law)
        / tip_motion_m_per_rad(theta, L), rel=1e-9)


def test_free_slope_is_the_finite_difference():
    for theta in (0.5, 2.0, 5.0):
        numeric = (free_effective_pressure_pa(theta + 1e-5, TABLE1)
                   - free_effective_pressure_pa(theta - 1e-5, TABLE1)) / 2e-5
        assert free_effective_pressure_slope_pa_per_rad(theta, TABLE1) == pytest.approx(
            numeric, rel=1e-7)


def test_force_range():
    g, p_crit = pressure_moment_per_pa_m3(TABLE1), critical_pressure_pa(TABLE1)
    # straight actuator, tip pushed sideways: h = L/2, F = 2 G p_crit / L
    assert tip_force_range_n(0.0, TABLE1) == pytest.approx(2 * g * p_crit / L, rel=1e-12)
    assert tip_force_range_n(0.0, TABLE1) == pytest.approx(1.4785e-3, rel=1e-4)
    angles = np.linspace(0.0, critical_angle_rad(TABLE1), 60)
    forces = [tip_force_range_n(a, TABLE1) for a in angles]
    assert np.all(np.diff(forces) < 0)
    assert forces[-1] == pytest.approx(0.0, abs=1e-12)
    # the dead zone shifts pressures, not forces
    assert tip_force_range_n(2.0, DEAD) == pytest.approx(tip_force_range_n(2.0, TABLE1),
                                                         rel=1e-12)
    # a bound below the free pressure of the angle gives no force at all
    assert tip_force_range_n(3.0, TABLE1, max_pressure_pa=1000.0) == 0.0
    assert tip_force_range_n(2.0, TABLE1, max_pressure_pa=60e3) == pytest.approx(
        g * (60e3 - free_effective_pressure_pa(2.0, TABLE1)) / tip_motion_m_per_rad(2.0, L))


def test_contact_moment_is_force_times_lever_for_a_body_contact():
    obj = DiscObject(0.4 * L, 0.35 * L, 0.1 * L)
    theta = contact_angle_rad(L, obj, 2 * math.pi)     # 1.83 rad, at s = 0.61 L
    geometry = contact_geometry(theta, L, obj)
    h = geometry.lever_arm_m
    assert geometry.arc_length_m < 0.7 * L
    assert 0.0 < h < 0.5 * tip_motion_m_per_rad(theta, L)   # a body contact: a shorter arm
    p = DEAD.dead_zone_pa + free_effective_pressure_pa(theta, DEAD) + 4e-4 * h / \
        pressure_moment_per_pa_m3(DEAD)
    moment = contact_moment_n_m(p, theta, DEAD)
    assert moment == pytest.approx(4e-4 * h, rel=1e-10)
    assert force_from_moment_n(moment, h) == pytest.approx(4e-4, rel=1e-10)
    # the tip estimate assumes the longer arm: it under-reads a body contact
    assert tip_force_estimate_n(p, theta, DEAD) < 0.5 * 4e-4
