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

"""Any failed frame resets the tracking: the estimator recovers by itself.

Before: after the camera's size changed (640x480 -> 320x240) every frame was
rejected with OpenCV's "!_src.empty() in function 'cvtColor'" until restart
(the old tracking window lay outside the new image).
"""

import numpy as np
import pytest

from actuator_model import TABLE1
from angle_estimator.estimator import AngleEstimator, EstimationError, EstimatorParameters
from angle_estimator.image_conversion import ImageFormatError, image_view
from plant_sim.camera import CameraParameters, CameraRenderer

LOOKS = dict(noise_std=4.0, blur_sigma_px=1.0, illumination_gradient=0.4)
#: the same scene through a camera at half the resolution (pixels binned 2x2)
HALF = dict(width_px=320, height_px=240, base_px=(160.0, 185.0),
            scale_px_per_m=125.0 / TABLE1.length_m, marker_radius_px=3.5, body_width_px=4.0)
RESUME_WITHIN_FRAMES = 3


def _message(image, encoding):
    """(height, width, encoding, step, is_bigendian, data) of an image message."""
    if encoding == 'mono8':
        image = np.ascontiguousarray(image[:, :, 0])
    if encoding == 'bgr8':
        image = np.ascontiguousarray(image[:, :, ::-1])
    step = image.shape[1] * (1 if encoding == 'mono8' else 3)
    return image.shape[0], image.shape[1], encoding, step, 0, image.tobytes()


def _sequence():
    """(message fields, true angle or None for a frame that cannot be measured, what)."""
    full = CameraRenderer(CameraParameters(**LOOKS), TABLE1.length_m)
    half = CameraRenderer(CameraParameters(**LOOKS, **HALF), TABLE1.length_m)
    angles = np.linspace(0.5, 3.5, 40)
    plan = (['full'] * 8 + ['half'] * 8 + ['full'] * 4 + ['bgr'] * 4 + ['mono'] + ['full'] * 4
            + ['nomarkers'] + ['half'] * 4 + ['full'] * 6)
    for angle, what in zip(angles, plan):
        renderer = half if what == 'half' else full
        image = renderer.render(float(angle)).image
        if what == 'nomarkers':
            yield _message(np.full_like(image, 90), 'rgb8'), None, what
        elif what == 'mono':
            yield _message(image, 'mono8'), None, what
        else:
            yield _message(image, 'bgr8' if what == 'bgr' else 'rgb8'), float(angle), what


def test_angles_resume_within_3_frames_after_size_encoding_and_content_changes():
    estimator = AngleEstimator()
    measured = []  # (index, error) of every published angle
    failures = []  # (index, what) of every frame that could not be measured
    frames = list(_sequence())
    for k, (fields, truth, what) in enumerate(frames):
        stamp_s = 10.0 + 0.1 * k
        try:
            view = image_view(*fields)
        except ImageFormatError as exc:
            estimator.reject(str(exc))
            failures.append((k, what))
            continue
        try:
            angle = estimator.estimate_view(view, stamp_s).angle_rad
        except EstimationError:
            failures.append((k, what))
            continue
        measured.append((k, abs(angle - truth)))
    measured_at = {k for k, _ in measured}
    # Every change of size or encoding, and every frame after a failure: measured soon.
    changes = [k for k in range(1, len(frames)) if frames[k][2] != frames[k - 1][2]]
    for k in changes + [k + 1 for k, _ in failures]:
        if k < len(frames) and frames[k][1] is not None:
            window = range(k, min(k + RESUME_WITHIN_FRAMES, len(frames)))
            assert measured_at & set(window), (
                f'no angle within {RESUME_WITHIN_FRAMES} frames of frame {k} '
                f'({frames[k][2]}); failures: {failures}')
    assert [what for _, what in failures] == ['mono', 'nomarkers']
    assert max(error for _, error in measured) <= 0.02
    stats = estimator.stats
    assert stats.measured == len(measured) and stats.rejected == 2
    assert stats.rejected_by_kind['image'] == 1 and stats.rejected_by_kind['root_not_found'] == 1


def test_the_calibration_applies_only_to_its_frame_size():
    estimator = AngleEstimator()
    full = CameraRenderer(CameraParameters(**LOOKS), TABLE1.length_m)
    half = CameraRenderer(CameraParameters(**LOOKS, **HALF), TABLE1.length_m)
    estimator.estimate(full.render(1.0).image)
    assert estimator.gate_status.startswith('calibrated')
    assert estimator.estimate(half.render(2.0).image).angle_rad == pytest.approx(2.0, abs=0.02)
    assert estimator.gate_status.startswith('uncalibrated: frame 320x240 px, calibration for '
                                            '640x480 px')
    estimator.estimate(full.render(1.5).image)
    assert estimator.gate_status.startswith('calibrated')


def test_an_unexpected_error_is_reported_resets_and_the_next_frame_is_measured(monkeypatch):
    from angle_estimator import estimator as module
    renderer = CameraRenderer(CameraParameters(**LOOKS), TABLE1.length_m)
    estimator = AngleEstimator()
    estimator.estimate(renderer.render(1.0).image)
    original = module.weighted_centre
    calls = []

    def broken(*args, **kwargs):
        calls.append(1)
        if len(calls) == 1:
            raise RuntimeError('boom')
        return original(*args, **kwargs)

    monkeypatch.setattr(module, 'weighted_centre', broken)
    with pytest.raises(EstimationError, match='unexpected RuntimeError: boom') as info:
        estimator.estimate(renderer.render(1.1).image)
    assert info.value.kind == 'internal'
    assert estimator.estimate(renderer.render(2.5).image).angle_rad == pytest.approx(2.5,
                                                                                   abs=0.02)
    assert estimator.stats.rejected_by_kind['internal'] == 1


@pytest.mark.parametrize('changes', [dict(), dict(method='paper'), dict(geometry_gate=False)])
def test_a_smaller_frame_after_tracking_is_measured_with_every_setting(changes):
    full = CameraRenderer(CameraParameters(**LOOKS), TABLE1.length_m)
    half = CameraRenderer(CameraParameters(**LOOKS, **HALF), TABLE1.length_m)
    estimator = AngleEstimator(EstimatorParameters(**changes))
    for angle in (1.0, 1.1, 1.2):
        estimator.estimate(full.render(angle).image)
    assert estimator.estimate(half.render(1.3).image).angle_rad == pytest.approx(1.3, abs=0.02)
