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
from angle_estimator.estimator import AngleEstimator, EstimationError, EstimatorParameters

ROOT = (320.0, 330.0)
LENGTH = 260.0


def _params(root=ROOT, **changes):
    """Parameters calibrated for the drawn scenes (root, L0 of this file; areas unknown)."""
    return EstimatorParameters(root_x_px=root[0], root_y_px=root[1], straight_length_px=LENGTH,
                               root_area_px=0, tip_area_px=0, **changes)


def _scene(draw, theta, beta=-math.pi / 2, root=ROOT, **kw):
    tip = geometry.arc_tip_px(root, theta, LENGTH, beta)
    s = np.linspace(0.0, 1.0, 40)
    body = [geometry.arc_tip_px(root, theta * f, LENGTH * f, beta) for f in s[1:]]
    return draw(root, tip, body=[root] + body, **kw), tip


@pytest.mark.parametrize('method', ['hsv', 'paper'])
@pytest.mark.parametrize('theta', [-2.0, 0.0, 0.5, 1.7, 3.0, 4.5])
def test_both_methods_recover_the_angle_of_a_clean_drawing(draw, method, theta):
    image, tip = _scene(draw, theta)
    result = AngleEstimator(_params(method=method)).estimate(image)
    np.testing.assert_allclose(result.tip_px, tip, atol=0.15)
    np.testing.assert_allclose(result.root_px, ROOT, atol=0.15)
    assert result.angle_rad == pytest.approx(theta, abs=0.01)


@pytest.mark.parametrize('beta', [0.0, 1.0, math.pi])
def test_other_base_axes(draw, beta):
    root = (320.0, 240.0)
    image, _ = _scene(draw, 1.2, beta=beta, root=root)
    est = AngleEstimator(_params(root, base_axis_rad=beta))
    assert est.estimate(image).angle_rad == pytest.approx(1.2, abs=0.01)


@pytest.mark.parametrize('method', ['hsv', 'paper'])
def test_bgr_order_gives_the_same_result(draw, method):
    image, _ = _scene(draw, 2.2)
    params = _params(method=method)
    rgb = AngleEstimator(params).estimate(image)
    bgr = AngleEstimator(params).estimate(np.ascontiguousarray(image[:, :, ::-1]), order='bgr')
    assert bgr.angle_rad == pytest.approx(rgb.angle_rad, abs=1e-9)


@pytest.mark.parametrize('red', [(230, 20, 60), (230, 50, 20)])  # hue ~175 and ~4: both sides of 0
def test_red_range_wraps_through_hue_zero(draw, red):
    image, tip = _scene(draw, 1.0, red=red)
    result = AngleEstimator(_params()).estimate(image)
    np.testing.assert_allclose(result.tip_px, tip, atol=0.15)


def test_hsv_ignores_speckle_noise_that_moves_the_paper_centroid(draw):
    image, tip = _scene(draw, 2.5, specks=300)
    hsv = AngleEstimator(_params()).estimate(image)
    printed = AngleEstimator(_params(method='paper', geometry_gate=False)).estimate(image)
    gated = AngleEstimator(_params(method='paper')).estimate(image)
    assert hsv.angle_rad == pytest.approx(2.5, abs=0.01)
    # As printed, every stray red pixel counts in the paper's centroid; with the gate
    # only the pixels of the chosen blob do.
    assert np.hypot(*(np.asarray(printed.tip_px) - tip)) > 5.0
    assert gated.angle_rad == pytest.approx(2.5, abs=0.01)


def test_tracking_follows_a_sequence_and_recovers_after_a_jump(draw):
    tracked = AngleEstimator(_params())
    fresh = _params(track=False)
    for theta in [0.5, 0.55, 0.6, 4.0, 4.05, -1.0, 2.0]:
        image, _ = _scene(draw, theta)
        result = tracked.estimate(image)
        assert result.angle_rad == pytest.approx(theta, abs=0.01)
        assert result.angle_rad == pytest.approx(AngleEstimator(fresh).estimate(image).angle_rad,
                                                 abs=1e-3)


def test_full_resolution_search_without_decimation(draw):
    image, _ = _scene(draw, 3.3)
    est = AngleEstimator(_params(coarse_step=1, track=False, intensity_weighted=False))
    assert est.estimate(image).angle_rad == pytest.approx(3.3, abs=0.01)


@pytest.mark.parametrize('method', ['hsv', 'paper'])
def test_missing_tip_marker_is_reported_by_name(draw, method):
    image, _ = _scene(draw, 1.0, red=(190, 190, 190))
    with pytest.raises(EstimationError, match='red'):
        AngleEstimator(_params(method=method)).estimate(image)


def test_missing_root_marker_is_reported_by_name(draw):
    image, _ = _scene(draw, 1.0, blue=(190, 190, 190))
    with pytest.raises(EstimationError, match='blue root marker not found'):
        AngleEstimator(_params()).estimate(image)


def test_too_small_marker_is_refused_with_its_area(draw):
    image, _ = _scene(draw, 1.0, radius_px=2.0)
    with pytest.raises(EstimationError, match='too small: largest blob .* < min_blob_area_px 20'):
        AngleEstimator(_params(morph_kernel_px=0)).estimate(image)


def test_error_after_tracking_resets_and_the_next_good_frame_is_measured(draw):
    est = AngleEstimator(_params())
    good, _ = _scene(draw, 1.0)
    est.estimate(good)
    bad, _ = _scene(draw, 1.0, red=(190, 190, 190))
    with pytest.raises(EstimationError):
        est.estimate(bad)
    other, _ = _scene(draw, -2.0)
    assert est.estimate(other).angle_rad == pytest.approx(-2.0, abs=0.01)


@pytest.mark.parametrize('image', [np.zeros((10, 10), np.uint8), np.zeros((10, 10, 3), float),
                                   np.zeros((0, 10, 3), np.uint8)])
def test_non_colour_arrays_are_refused(image):
    with pytest.raises(EstimationError):
        AngleEstimator().estimate(image)


@pytest.mark.parametrize('changes, match', [
    ({'method': 'magic'}, 'method must be one of hsv, paper'),
    ({'red_hue_min': 180}, 'red_hue_min must be in \\[0, 179\\]'),
    ({'blue_sat_min': 256}, 'blue_sat_min'),
    ({'blue_hue_min': 140}, 'only the red range may wrap'),
    ({'min_blob_area_px': 0}, 'min_blob_area_px'),
    ({'coarse_step': 0}, 'coarse_step'),
    ({'straight_length_px': -1.0}, 'straight_length_px'),
    ({'locus_tolerance_px': 0.0}, 'locus_tolerance_px must be in'),
    ({'max_angle_rad': 7.0}, 'max_angle_rad must be in'),
    ({'max_rate_rad_s': -1.0}, 'max_rate_rad_s must be in'),
    ({'root_x_px': float('inf')}, 'root_x_px must be finite'),
    ({'calibration_width_px': -1}, 'calibration_width_px must be in'),
    ({'geometry_gate': 'yes'}, 'geometry_gate must be of type bool'),
    ({'base_axis_rad': float('nan')}, 'base_axis_rad must be finite'),
    ({'min_blob_area_px': '20'}, 'min_blob_area_px must be of type int'),
    ({'track': 1}, 'track must be of type bool'),
    ({'weight_floor': 4.5}, 'weight_floor must be of type int'),
])
def test_bad_parameters_are_refused_by_name(changes, match):
    with pytest.raises(ValueError, match=match):
        EstimatorParameters().replace(**changes)


def test_a_jump_faster_than_the_actuator_is_rejected_by_the_stamps(draw):
    est = AngleEstimator(_params(max_rate_rad_s=20.0))
    before, _ = _scene(draw, 0.5)
    after, _ = _scene(draw, 2.5)
    est.estimate(before, stamp_s=1.0)
    with pytest.raises(EstimationError, match='faster than max_rate_rad_s 20') as info:
        est.estimate(after, stamp_s=1.01)  # 2 rad in 10 ms
    assert info.value.kind == 'too_fast'
    # 2 rad in 0.2 s is within 20 rad/s * 0.2 s + rate_margin_rad.
    assert est.estimate(after, stamp_s=1.2).angle_rad == pytest.approx(2.5, abs=0.01)
    stats = est.stats
    assert (stats.measured, stats.rejected, stats.rejected_by_kind['too_fast']) == (2, 1, 1)
    assert 'faster than' in stats.last_rejection


def test_a_frame_that_failed_before_estimate_is_counted_and_resets_the_tracking(draw):
    est = AngleEstimator(_params())
    image, _ = _scene(draw, 1.0)
    est.estimate(image)
    est.reject('unsupported encoding mono8')
    assert est.stats.rejected_by_kind['image'] == 1
    assert est.estimate(image).angle_rad == pytest.approx(1.0, abs=0.01)
