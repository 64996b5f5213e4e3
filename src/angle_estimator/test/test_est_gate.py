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

"""The geometry gate: locus of tips (eqs. 22-23), root, rate, area and body checks."""

import math
import warnings

import numpy as np
import pytest

from actuator_model import TABLE1, critical_angle_rad
from angle_estimator import geometry
from angle_estimator.estimator import AngleEstimator, EstimationError, EstimatorParameters
from angle_estimator.gate import GeometryGate, body_contrast
from angle_estimator.markers import Blob
from plant_sim.camera import CameraParameters, CameraRenderer
from plant_sim.dynamics import PlantParameters, PlantSaturationWarning, PlantSimulator

ROOT = (320.0, 370.0)
L0 = 250.0
AXES = [-math.pi / 2, 0.0, 0.7, math.pi]
ANGLES = np.array([-5.9, -5.5, -3.0, -1.0, -0.2, 0.0, 0.3, 1.0, 2.5, math.pi, 4.0, 5.5, 5.9])


def locus_residuals(tips, beta=geometry.DEFAULT_BASE_AXIS_RAD):
    """Return (theta, residual) arrays of geometry.scalar_locus_residual over the tips."""
    pairs = [geometry.scalar_locus_residual(ROOT, tip, L0, beta) for tip in np.atleast_2d(tips)]
    return np.array([t for t, _ in pairs]), np.array([r for _, r in pairs])


@pytest.mark.parametrize('beta', AXES)
def test_locus_residual_is_zero_on_arcs_and_the_radial_offset_off_them(beta):
    tips = geometry.arc_tip_px(ROOT, ANGLES, L0, beta)
    theta, residual = locus_residuals(tips, beta)
    np.testing.assert_allclose(theta, ANGLES, atol=1e-9)
    np.testing.assert_allclose(residual, 0.0, atol=1e-9)
    # Moved along the chord's ray by d: same theta, residual d.
    chord = tips - np.asarray(ROOT)
    unit = chord / np.linalg.norm(chord, axis=1)[:, None]
    theta2, residual2 = locus_residuals(tips + 7.0 * unit, beta)
    np.testing.assert_allclose(theta2, ANGLES, atol=1e-9)
    np.testing.assert_allclose(residual2, 7.0, atol=1e-9)


def test_locus_residual_agrees_with_eq22_r_theta_equals_l0():
    # On the locus R * theta = L0 (eq. 22 corrected); off it, it does not.
    bent = ANGLES[ANGLES != 0]
    tips = geometry.arc_tip_px(ROOT, bent, L0)
    radius = np.array([geometry.scalar_radius_of_curvature(ROOT, tip) for tip in tips])
    np.testing.assert_allclose(radius * bent, L0, rtol=1e-9)
    _, residual = geometry.scalar_locus_residual(ROOT, (420.0, 300.0), L0)
    assert abs(residual) > 30.0


@pytest.mark.parametrize('beta', AXES)
def test_locus_box_holds_every_tip_and_little_more(beta):
    box = geometry.locus_box_px(ROOT, L0, 6.0, beta)
    tips = geometry.arc_tip_px(ROOT, np.linspace(-6.0, 6.0, 20001), L0, beta)
    low, high = tips.min(axis=0), tips.max(axis=0)
    assert box[0] <= low[0] and box[1] <= low[1] and box[2] >= high[0] and box[3] >= high[1]
    np.testing.assert_allclose(box, [*low, *high], atol=L0 / 500)
    grown = geometry.locus_box_px(ROOT, L0, 6.0, beta, pad_px=10.0)
    np.testing.assert_allclose(np.subtract(grown, box), [-10, -10, 10, 10], atol=1e-9)


def test_defaults_are_plant_sims_default_camera_and_actuator():
    p, camera = EstimatorParameters(), CameraParameters()
    renderer = CameraRenderer(camera, TABLE1.length_m)
    assert (p.calibration_width_px, p.calibration_height_px) == (camera.width_px,
                                                                 camera.height_px)
    assert p.root_px == camera.base_px and p.base_axis_rad == camera.base_axis_rad
    assert p.straight_length_px == pytest.approx(renderer.length_px, abs=1e-9)
    found = AngleEstimator().estimate(renderer.render(0.0).image)
    assert found.root_area_px == pytest.approx(p.root_area_px, rel=0.1)
    assert found.tip_area_px == pytest.approx(p.tip_area_px, rel=0.1)
    # The range covers what the actuator of Table 1 can reach ...
    assert p.max_angle_rad >= critical_angle_rad(TABLE1)
    # ... and the rate limit the fastest bend of plant_sim's default plant (60 kPa on, off).
    plant = PlantSimulator(PlantParameters())
    fastest = 0.0
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', PlantSaturationWarning)  # 60 kPa > p_crit, as meant
        for command in (60e3, 0.0):
            plant.set_command(command)
            for _ in range(300):
                plant.advance(0.01)
                fastest = max(fastest, abs(plant.angular_velocity_rad_s))
    assert 10.0 < fastest < p.max_rate_rad_s


def _gate(**changes):
    gate = GeometryGate(EstimatorParameters(**changes))
    gate.set_frame_size(640, 480)
    return gate


def _tip(angle, area=145, offset=(0.0, 0.0)):
    x, y = geometry.arc_tip_px(ROOT, angle, L0)
    return Blob((x + offset[0], y + offset[1]), area, (int(x) - 6, int(y) - 6, 12, 12))


ROOT_BLOB = Blob(ROOT, 145, (314, 364, 12, 12))
BLANK = np.zeros((480, 640, 3), np.uint8)


def test_root_nearest_the_calibration_wins_and_a_far_one_is_refused_with_the_reason():
    gate = _gate()
    near = Blob((323.0, 368.0), 140, (0, 0, 1, 1))
    nearer = Blob((321.0, 370.5), 150, (0, 0, 1, 1))
    assert gate.select_root([near, nearer]) is nearer
    with pytest.raises(EstimationError, match='30.0 px from the calibrated root') as info:
        gate.select_root([Blob((350.0, 370.0), 145, (0, 0, 1, 1))])
    assert info.value.kind == 'root_off_calibration'
    with pytest.raises(EstimationError, match='merged with another object') as info:
        gate.select_root([Blob(ROOT, 400, (0, 0, 1, 1))])
    assert info.value.kind == 'area'


def test_tip_checks_name_their_reason():
    gate = _gate()
    assert gate.tip_check(_tip(2.0), ROOT, None)[1:] == ('', '')
    assert gate.tip_check(_tip(2.0, offset=(20.0, 0.0)), ROOT, None)[1] == 'off_locus'
    assert gate.tip_check(_tip(2.0, area=60), ROOT, None)[1] == 'area'
    assert gate.tip_check(_tip(2.0, area=300), ROOT, None)[1] == 'area'
    narrow = _gate(max_angle_rad=5.0)
    assert narrow.tip_check(_tip(5.5), ROOT, None)[1] == 'angle_range'
    # Uncalibrated (L0 = 0): no locus, no calibrated area; the angle range still holds.
    free = _gate(straight_length_px=0.0, max_angle_rad=5.0)
    assert free.tip_check(_tip(2.0, offset=(20.0, 0.0), area=60), ROOT, None)[1] == ''
    assert free.tip_check(_tip(5.5), ROOT, None)[1] == 'angle_range'


def test_rate_limit_uses_the_interval_between_stamps():
    gate = _gate(max_rate_rad_s=10.0, rate_margin_rad=0.1)
    gate.accept(ROOT_BLOB, _tip(1.0), 1.0, 5.0, 50.0)
    assert gate.tip_check(_tip(1.5), ROOT, 5.04)[1] == ''        # 0.5 <= 10 * 0.04 + 0.1
    assert gate.tip_check(_tip(1.6), ROOT, 5.04)[1] == 'too_fast'
    assert gate.tip_check(_tip(1.6), ROOT, 5.1)[1] == ''         # more time, more reach
    assert gate.tip_check(_tip(3.0), ROOT, None)[1] == ''        # no stamp: no rate limit
    gate.begin_frame(4.0)                                        # time ran backwards
    assert gate.history is None
    assert _gate(max_rate_rad_s=0.0).tip_check(_tip(3.0), ROOT, 5.001)[1] == ''


def test_of_two_tips_on_the_locus_the_one_at_the_end_of_the_body_wins():
    renderer = CameraRenderer(CameraParameters(noise_std=5.0), TABLE1.length_m)
    image = renderer.render(2.0).image
    gate = _gate()
    true_tip, stray = _tip(2.0), _tip(-1.5)
    assert body_contrast(image, ROOT, true_tip.centre_px, -math.pi / 2, 13.0) > 50.0
    assert body_contrast(image, ROOT, stray.centre_px, -math.pi / 2, 13.0) < 10.0
    for order in ([true_tip, stray], [stray, true_tip]):
        blob, angle = gate.select_tip(order, ROOT, None, image)
        assert blob is true_tip and angle == pytest.approx(2.0, abs=1e-9)
    # Without a body to tell them apart the frame is ambiguous, not guessed.
    with pytest.raises(EstimationError, match='no single one ends a visible body') as info:
        gate.select_tip([true_tip, stray], ROOT, None, BLANK)
    assert info.value.kind == 'ambiguous'


def test_no_tip_candidate_reports_the_most_telling_reason():
    gate = _gate()
    with pytest.raises(EstimationError, match='not found near the locus') as info:
        gate.select_tip([], ROOT, None, BLANK)
    assert info.value.kind == 'tip_not_found'
    with pytest.raises(EstimationError, match=r'off the locus .* \(and 1 other red blobs\)'):
        gate.select_tip([_tip(1.0, offset=(0, 40)), _tip(1.0, offset=(0, -40))], ROOT, None,
                        BLANK)


def test_uncalibrated_gate_refuses_to_guess_between_blue_blobs_without_history():
    gate = _gate(straight_length_px=0.0)
    a, b = Blob((100.0, 100.0), 145, (0, 0, 1, 1)), Blob(ROOT, 145, (0, 0, 1, 1))
    with pytest.raises(EstimationError, match='2 blue blobs and no calibration') as info:
        gate.select_root([a, b])
    assert info.value.kind == 'ambiguous'
    gate.accept(b, _tip(1.0), 1.0, None, 50.0)
    assert gate.select_root([a, b]) is b   # the root stays where it was


def test_status_says_what_the_gate_checks():
    assert _gate().status.startswith('calibrated: root (320.0, 370.0) px, L0 250.0 px')
    assert _gate(straight_length_px=0.0).status.startswith('uncalibrated (straight_length_px 0)')
    assert _gate(geometry_gate=False).status.startswith('off')
    any_size = GeometryGate(EstimatorParameters(calibration_width_px=0,
                                                calibration_height_px=0))
    any_size.set_frame_size(1000, 800)
    assert any_size.calibrated

