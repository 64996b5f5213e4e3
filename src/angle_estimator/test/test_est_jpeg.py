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

"""Accuracy on JPEG-compressed frames at image_transport's default quality.

Frames go through the compressed plugin's path as the project reproduces it
(`actuator_ros_utils.compressed_image`: OpenCV JPEG, colour coded as BGR),
at its default `jpeg_quality`, and back. Goal: within 0.02 rad of the truth.
docs/estimator.md has the table for qualities 50..95.
"""

import numpy as np
import pytest

from actuator_model import TABLE1
from actuator_ros_utils.compressed_image import DEFAULT_JPEG_QUALITY, decode, encode
from angle_estimator.estimator import AngleEstimator
from plant_sim.camera import CameraParameters, CameraRenderer

ANGLES = np.round(np.arange(-5.5, 5.51, 0.25), 2)
CONDITIONS = {
    'clean': dict(),
    'noise+blur+light': dict(noise_std=5.0, blur_sigma_px=1.0, illumination_gradient=0.5,
                             illumination_angle_rad=0.5),
}


def test_the_default_quality_is_image_transports():
    assert DEFAULT_JPEG_QUALITY == 95  # compressed_image_transport's jpeg_quality default


@pytest.mark.parametrize('encoding', ['rgb8', 'bgr8'])
@pytest.mark.parametrize('condition', list(CONDITIONS))
def test_jpeg_at_the_default_quality_is_within_0_02_rad(condition, encoding):
    camera = CameraParameters(encoding=encoding, seed=2, **CONDITIONS[condition])
    renderer = CameraRenderer(camera, TABLE1.length_m)
    estimator = AngleEstimator()
    errors = []
    for angle in ANGLES:
        payload = encode(renderer.render(float(angle)).image, encoding, 'jpeg',
                         jpeg_quality=DEFAULT_JPEG_QUALITY)
        decoded = decode(payload.data, payload.format)
        order = 'rgb' if decoded.encoding == 'rgb8' else 'bgr'
        errors.append(estimator.estimate(decoded.pixels, order).angle_rad - angle)
    errors = np.abs(errors)
    worst = int(np.argmax(errors))
    assert errors.max() <= 0.02, f'{errors.max():.4f} rad at {ANGLES[worst]} rad'
