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

"""Accuracy on plant_sim's rendered frames (the same images for both methods)."""

import math

import numpy as np
import pytest

from actuator_model import TABLE1
from angle_estimator.estimator import AngleEstimator, EstimatorParameters
from angle_estimator.image_conversion import image_view
from plant_sim.camera import CameraParameters, CameraRenderer

ANGLES = np.round(np.concatenate([-np.arange(0.25, 5.51, 0.25)[::-1], np.arange(0.0, 5.51, 0.25)]),
                  2)
CONDITIONS = {
    'clean': dict(),
    'noise+blur+light': dict(noise_std=5.0, blur_sigma_px=1.0, illumination_gradient=0.5,
                             illumination_angle_rad=0.5),
    'harsh': dict(noise_std=8.0, blur_sigma_px=1.5, illumination_gradient=0.6,
                  illumination_angle_rad=2.0),
}


def _errors(condition, method, seed=1, **estimator_kw):
    renderer = CameraRenderer(CameraParameters(seed=seed, **CONDITIONS[condition]),
                              TABLE1.length_m)
    estimator = AngleEstimator(EstimatorParameters(method=method, **estimator_kw))
    errors = []
    for angle in ANGLES:
        frame = renderer.render(float(angle))
        errors.append(estimator.estimate(frame.image).angle_rad - angle)
    return np.abs(errors)


@pytest.mark.parametrize('condition', list(CONDITIONS))
def test_hsv_is_within_0_02_rad_at_every_angle_both_signs(condition):
    errors = _errors(condition, 'hsv')
    worst = int(np.argmax(errors))
    assert errors.max() <= 0.02, f'{errors.max():.4f} rad at {ANGLES[worst]} rad'


@pytest.mark.parametrize('condition', ['clean', 'noise+blur+light'])
def test_paper_method_measures_the_same_images(condition):
    # Compared side by side in docs/estimator.md; here only: it works on these renders
    # (in 'harsh' light, stray pixels over its fixed threshold cost it up to ~0.1 rad).
    errors = _errors(condition, 'paper')
    assert errors.max() <= 0.05


def test_without_tracking_the_result_is_the_same_within_noise():
    tracked = _errors('noise+blur+light', 'hsv')
    fresh = _errors('noise+blur+light', 'hsv', track=False)
    assert fresh.max() <= 0.02
    np.testing.assert_allclose(tracked, fresh, atol=5e-3)


def test_bgr8_frames_through_the_message_view():
    renderer = CameraRenderer(CameraParameters(encoding='bgr8', **CONDITIONS['noise+blur+light']),
                              TABLE1.length_m)
    estimator = AngleEstimator()
    for angle in (-4.0, 0.7, 5.5):
        image = renderer.render(angle).image
        height, width, _ = image.shape
        view = image_view(height, width, 'bgr8', width * 3, 0, image.tobytes())
        assert estimator.estimate_view(view).angle_rad == pytest.approx(angle, abs=0.02)


def test_another_pose_with_its_base_axis():
    camera = CameraParameters(base_px=(120.0, 240.0), base_axis_rad=0.0, seed=4,
                              **CONDITIONS['noise+blur+light'])
    renderer = CameraRenderer(camera, TABLE1.length_m)
    estimator = AngleEstimator(EstimatorParameters(base_axis_rad=0.0, root_x_px=120.0,
                                                   root_y_px=240.0))
    for angle in (-3.0, 0.0, 2.0, 5.0):
        assert estimator.estimate(renderer.render(angle).image).angle_rad == pytest.approx(
            angle, abs=0.02)


def test_a_slow_sweep_as_the_node_sees_it():
    renderer = CameraRenderer(CameraParameters(**CONDITIONS['harsh']), TABLE1.length_m)
    estimator = AngleEstimator()
    sweep = 5.5 * np.sin(np.linspace(0.0, 2 * math.pi, 120))
    errors = [estimator.estimate(renderer.render(a).image).angle_rad - a for a in sweep]
    assert np.max(np.abs(errors)) <= 0.02
