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

import math

import numpy as np
import pytest

from angle_estimator import geometry
from angle_estimator.geometry import DEFAULT_BASE_AXIS_RAD


# References: the paper's eqs. (22)-(23) in its (x, y) of Figure 11, and vectorised numpy
# forms of the chord, angle, chord-length ratio, locus residual and radius of curvature
# that the package's scalar functions are checked against.

def chord_components(root_px, tip_px, base_axis_rad: float = DEFAULT_BASE_AXIS_RAD):
    """Return (chord.a, chord.b) [px] of the chord root -> tip; vectorised over leading axes."""
    d = np.asarray(tip_px, dtype=float) - np.asarray(root_px, dtype=float)
    c, s = math.cos(base_axis_rad), math.sin(base_axis_rad)
    return d[..., 0] * c + d[..., 1] * s, -d[..., 0] * s + d[..., 1] * c


def bending_angle_rad(root_px, tip_px, base_axis_rad: float = DEFAULT_BASE_AXIS_RAD):
    """Return theta = 2 atan2(chord.b, chord.a) [rad], eq. (23) signed; vectorised."""
    along, lateral = chord_components(root_px, tip_px, base_axis_rad)
    return 2.0 * np.arctan2(lateral, along)


def chord_length_ratio(angle_rad):
    """Return |chord| / L0 = 2 sin(theta / 2) / theta (1 at 0); vectorised."""
    return np.sinc(np.asarray(angle_rad, dtype=float) / (2.0 * math.pi))


def locus_residual_px(root_px, tip_px, length_px: float,
                      base_axis_rad: float = DEFAULT_BASE_AXIS_RAD):
    """Return (theta [rad], |chord| - L0 * chord_length_ratio(theta) [px]); vectorised."""
    along, lateral = chord_components(root_px, tip_px, base_axis_rad)
    theta = 2.0 * np.arctan2(lateral, along)
    return theta, np.hypot(along, lateral) - length_px * chord_length_ratio(theta)


def radius_of_curvature_px(root_px, tip_px, base_axis_rad: float = DEFAULT_BASE_AXIS_RAD):
    """Signed radius of curvature R [px] of the arc through root and tip, eq. (22) corrected.

    R = |chord|^2 / (2 chord.b), which is the paper's
    (x^2 + (L0 - y)^2) / (2 x) with x = chord.b, L0 - y = chord.a; positive
    when bending towards +b, infinite (inf with the sign of +0) when straight.
    Vectorised.
    """
    along, lateral = chord_components(root_px, tip_px, base_axis_rad)
    with np.errstate(divide='ignore', invalid='ignore'):
        radius = (along ** 2 + lateral ** 2) / (2.0 * lateral)
    return radius


def paper_xy_px(root_px, tip_px, straight_length_px: float,
                base_axis_rad: float = DEFAULT_BASE_AXIS_RAD):
    """Return the paper's (x, y) of Figure 11 [px]: x = chord.b, y = L0 - chord.a."""
    along, lateral = chord_components(root_px, tip_px, base_axis_rad)
    return lateral, straight_length_px - along


def paper_radius_px(x_px, y_px, straight_length_px: float):
    """Eq. (22) with the misprint corrected: R = (x^2 + y^2 - 2 L0 y + L0^2) / (2 x) [px]."""
    x = np.asarray(x_px, dtype=float)
    y = np.asarray(y_px, dtype=float)
    length = straight_length_px
    with np.errstate(divide='ignore', invalid='ignore'):
        return (x ** 2 + y ** 2 - 2.0 * length * y + length ** 2) / (2.0 * x)


def paper_angle_rad(x_px, y_px, straight_length_px: float):
    """Eq. (23) as printed: theta = 2 acos((L0 - y) / sqrt(x^2 + (L0 - y)^2)), unsigned [rad]."""
    x = np.asarray(x_px, dtype=float)
    along = straight_length_px - np.asarray(y_px, dtype=float)
    return 2.0 * np.arccos(along / np.hypot(x, along))

ANGLES = np.array([-5.5, -3.0, -1.0, -0.2, 0.0, 0.3, 1.0, 2.5, math.pi, 4.0, 5.5, 6.2])
AXES = [-math.pi / 2, 0.0, 0.7, math.pi]


@pytest.mark.parametrize('beta', AXES)
def test_angle_of_an_ideal_arc_is_recovered_both_signs_up_to_2pi(beta):
    root = (300.0, 400.0)
    tips = geometry.arc_tip_px(root, ANGLES, 250.0, beta)
    np.testing.assert_allclose(bending_angle_rad(root, tips, beta), ANGLES,
                               atol=1e-9)


@pytest.mark.parametrize('beta', AXES)
def test_radius_times_angle_is_the_arc_length(beta):
    root = (300.0, 400.0)
    bent = ANGLES[ANGLES != 0]
    tips = geometry.arc_tip_px(root, bent, 250.0, beta)
    radius = radius_of_curvature_px(root, tips, beta)
    np.testing.assert_allclose(radius * bent, 250.0, rtol=1e-9)
    assert np.all(np.sign(radius) == np.sign(bent))


def test_straight_actuator_has_infinite_radius_and_zero_angle():
    root = (10.0, 100.0)
    tip = geometry.arc_tip_px(root, 0.0, 80.0)
    np.testing.assert_allclose(tip, (10.0, 20.0), atol=1e-12)  # default axis: up
    assert bending_angle_rad(root, tip) == pytest.approx(0.0, abs=1e-12)
    assert abs(radius_of_curvature_px(root, tip)) > 1e12  # cos(-pi/2) is not 0 in floats
    assert math.isinf(radius_of_curvature_px(root, (90.0, 100.0), 0.0))


def test_default_axis_positive_angle_bends_right():
    tip = geometry.arc_tip_px((0.0, 0.0), 1.0, 100.0)
    assert tip[0] > 0 and tip[1] < 0


@pytest.mark.parametrize('theta', [0.2, 1.0, 3.0, 5.5])
def test_paper_equations_agree_with_chord_form_for_positive_bends(theta):
    # Eq. (22) corrected and eq. (23) in the paper's (x, y): the same numbers.
    root, length = (50.0, 300.0), 200.0
    tip = geometry.arc_tip_px(root, theta, length)
    x, y = paper_xy_px(root, tip, length)
    assert paper_angle_rad(x, y, length) == pytest.approx(theta, abs=1e-9)
    assert paper_radius_px(x, y, length) == pytest.approx(length / theta, rel=1e-9)
    assert radius_of_curvature_px(root, tip) == pytest.approx(length / theta, rel=1e-9)


def test_printed_eq22_without_the_y_is_wrong():
    # The printed "-2 L0" (no y) does not give L0 / theta; the corrected one does.
    root, length, theta = (0.0, 0.0), 200.0, 1.5
    x, y = paper_xy_px(root, geometry.arc_tip_px(root, theta, length), length)
    printed = (x ** 2 + y ** 2 - 2 * length + length ** 2) / (2 * x)
    assert abs(printed - length / theta) > 1.0


def test_chord_length_ratio_matches_the_arc():
    tips = geometry.arc_tip_px((0.0, 0.0), ANGLES, 100.0)
    np.testing.assert_allclose(np.hypot(tips[:, 0], tips[:, 1]) / 100.0,
                               chord_length_ratio(ANGLES), atol=1e-12)


@pytest.mark.parametrize('beta', AXES)
def test_calibration_from_a_straight_actuator(beta):
    root = (123.0, 321.0)
    tip = geometry.arc_tip_px(root, 0.0, 150.0, beta)
    axis, length = geometry.calibrate_from_markers(root, tip)
    assert math.cos(axis - beta) == pytest.approx(1.0, abs=1e-12)
    assert length == pytest.approx(150.0, rel=1e-12)


def test_calibration_refuses_coincident_markers():
    with pytest.raises(ValueError, match='coincide'):
        geometry.calibrate_from_markers((1.0, 2.0), (1.0, 2.0))


@pytest.mark.parametrize('beta', AXES)
def test_the_scalar_functions_equal_their_vectorised_twins(beta):
    """scalar_* (math, one candidate) agree with the numpy functions.

    On ideal tips, noisy candidates anywhere in and around the image, the root itself and
    exact zeros.
    """
    rng = np.random.default_rng(3)
    root = (300.0, 400.0)
    tips = list(geometry.arc_tip_px(root, ANGLES, 250.0, beta)) \
        + list(rng.uniform(-100, 740, (200, 2))) + [root, (300.0, 150.0), (550.0, 400.0)]
    for tip in tips:
        tip = (float(tip[0]), float(tip[1]))
        theta, residual = locus_residual_px(root, tip, 250.0, beta)
        s_theta, s_residual = geometry.scalar_locus_residual(root, tip, 250.0, beta)
        assert s_theta == pytest.approx(float(theta), abs=1e-12)
        assert s_residual == pytest.approx(float(residual), abs=1e-9)
        assert geometry.scalar_bending_angle(root, tip, beta) == pytest.approx(
            float(bending_angle_rad(root, tip, beta)), abs=1e-12)
        expected = float(radius_of_curvature_px(root, tip, beta))
        got = geometry.scalar_radius_of_curvature(root, tip, beta)
        if math.isnan(expected):
            assert math.isnan(got)
        else:
            assert got == pytest.approx(expected, rel=1e-12)
    for theta in ANGLES:
        assert geometry.scalar_chord_length_ratio(float(theta)) == pytest.approx(
            float(chord_length_ratio(theta)), abs=1e-15)
    assert math.isnan(geometry.scalar_radius_of_curvature(root, root, beta))


@pytest.mark.parametrize('beta', AXES)
def test_scalar_arc_tip_equals_arc_tip_px(beta):
    """Within 1e-7 px: arc_tip_px writes 1 - cos(theta), the scalar one 2 sin^2(theta / 2).

    1 - cos(theta) loses digits for small theta.
    """
    root = (300.0, 400.0)
    angles = np.concatenate((ANGLES, [-1e-10, 1e-10, 1e-6, -1e-4]))
    expected = geometry.arc_tip_px(root, angles, 250.0, beta)
    got = [geometry.scalar_arc_tip(root, float(theta), 250.0, beta) for theta in angles]
    np.testing.assert_allclose(got, expected, atol=1e-7, rtol=0)
