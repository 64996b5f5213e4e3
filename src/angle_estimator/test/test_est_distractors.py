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

"""Objects of the markers' colours elsewhere in the frame never give a wrong angle.

plant_sim frames (default camera, the estimator's default calibration) with
red and blue discs, boxes and thin lines drawn at several places, at true
angles from -5.5 to 5.5 rad, for both methods: every angle that is
published is within 0.05 rad of the truth; a frame may be rejected (the
count of rejections is bounded so that rejecting everything cannot pass).
Before the geometry gate, a 70x40 px red box in a corner of a 3.0 rad frame
gave 1.37 rad.
"""

import math

import cv2
import numpy as np
import pytest

from actuator_model import TABLE1
from angle_estimator import geometry
from angle_estimator.estimator import AngleEstimator, EstimationError, EstimatorParameters
from plant_sim.camera import CameraParameters, CameraRenderer

RED, BLUE = (220, 30, 30), (30, 60, 220)  # plant_sim's marker colours (RGB)
LOOKS = dict(noise_std=5.0, blur_sigma_px=1.0, illumination_gradient=0.5,
             illumination_angle_rad=0.5)
TOLERANCE_RAD = 0.05


def _disc(centre, colour, radius=6):
    return lambda image: cv2.circle(image, centre, radius, colour, -1, cv2.LINE_AA)


def _box(corner0, corner1, colour):
    return lambda image: cv2.rectangle(image, corner0, corner1, colour, -1)


def _line(point0, point1, colour, thickness=3):
    return lambda image: cv2.line(image, point0, point1, colour, thickness, cv2.LINE_AA)


def _on_locus(angle_rad):
    """Pixel where the default camera's tip sits at angle_rad (a disc there fits the geometry)."""
    x, y = geometry.arc_tip_px((320.0, 370.0), angle_rad, 250.0)
    return int(round(x)), int(round(y))


DISTRACTORS = {
    'red box 70x40 top left': _box((0, 0), (70, 40), RED),
    'red box 70x40 bottom right': _box((569, 439), (639, 479), RED),
    'red box 70x40 on the locus': _box((120, 180), (190, 220), RED),
    'red box 70x40 above the tip': _box((290, 60), (360, 100), RED),
    'red disc far left': _disc((60, 300), RED),
    'red disc inside the locus': _disc((200, 200), RED),
    'red disc right': _disc((450, 250), RED),
    'red disc near the root': _disc((180, 330), RED),
    'red disc at the straight tip': _disc(_on_locus(0.0), RED),
    'red disc on the locus at 2.0 rad': _disc(_on_locus(2.0), RED),
    'red disc on the locus at -3.0 rad': _disc(_on_locus(-3.0), RED),
    'red disc on the locus at 4.5 rad': _disc(_on_locus(4.5), RED),
    'red disc on the locus at -5.5 rad': _disc(_on_locus(-5.5), RED),
    'red cable across the bottom': _line((0, 470), (639, 462), RED),
    'red line across the middle': _line((0, 250), (639, 250), RED),
    'red diagonal': _line((0, 0), (639, 479), RED),
    'red vertical line': _line((560, 0), (560, 479), RED),
    'red short line': _line((150, 150), (230, 160), RED),
    'blue disc near the root': _disc((350, 380), BLUE),
    'blue disc far': _disc((100, 100), BLUE),
    'blue disc on the locus': _disc((250, 250), BLUE),
    'blue box': _box((400, 380), (470, 420), BLUE),
    'blue line': _line((0, 440), (639, 440), BLUE),
}
ANGLES = np.round(np.arange(-5.5, 5.51, 0.5), 2)
#: the sweep: the node's view of a 5.5 rad sine at 100 Hz (up to 0.29 rad per frame)
SWEEP = 5.5 * np.sin(np.linspace(0.0, 2 * math.pi, 120))
SWEEP_DT_S = 0.01


@pytest.fixture(scope='module')
def renderer():
    return CameraRenderer(CameraParameters(**LOOKS), TABLE1.length_m)


@pytest.fixture(scope='module')
def rendered(renderer):
    """Render true angle -> frame once for every test of this module."""
    return {float(a): renderer.render(float(a)).image for a in np.concatenate([ANGLES, SWEEP])}


def _run(frames, method, stamps=None, estimator=None):
    """(errors of published angles, rejection kinds) over the frames."""
    estimator = estimator or AngleEstimator(EstimatorParameters(method=method))
    errors, rejected = [], []
    for k, (image, truth) in enumerate(frames):
        stamp = {} if stamps is None else {'stamp_s': stamps[k]}
        try:
            errors.append(estimator.estimate(image, **stamp).angle_rad - truth)
        except EstimationError as exc:
            rejected.append(exc.kind)
    return np.abs(errors), rejected


def _frames(rendered, angles, draw):
    for angle in angles:
        image = rendered[float(angle)].copy()
        draw(image)
        yield image, float(angle)


@pytest.mark.parametrize('method', ['hsv', 'paper'])
def test_the_reported_distractor_frames_give_the_right_angle_or_none(renderer, method):
    # The reported case: 3.0 rad, a 70x40 px red box in a corner, or a thin red cable.
    for name in ('red box 70x40 top left', 'red cable across the bottom'):
        frame = {3.0: renderer.render(3.0).image}
        errors, rejected = _run(_frames(frame, [3.0], DISTRACTORS[name]), method)
        assert not rejected, f'{name}: {rejected}'
        assert errors.max() <= TOLERANCE_RAD, f'{name}: {errors.max():.3f} rad off'


def _check_every_distractor(rendered, method, names, angles, stamps, what):
    """Every published angle within the tolerance; at most 5 % rejected; prints the counts."""
    worst, rejected = 0.0, {}
    for name in names:
        errors, kinds = _run(_frames(rendered, angles, DISTRACTORS[name]), method, stamps)
        if len(errors):
            assert errors.max() <= TOLERANCE_RAD, f'{name}: {errors.max():.3f} rad off'
            worst = max(worst, float(errors.max()))
        if kinds:
            rejected[name] = len(kinds)
    total = len(names) * len(angles)
    print(f'\n{method}: {what}: worst {worst:.4f} rad, rejected {sum(rejected.values())} '
          f'of {total}: {rejected}')
    assert sum(rejected.values()) <= 0.05 * total


@pytest.mark.parametrize('method', ['hsv', 'paper'])
def test_single_frames_with_a_distractor_are_right_or_rejected(rendered, method):
    _check_every_distractor(rendered, method, list(DISTRACTORS), ANGLES, None, 'single frames')


@pytest.mark.parametrize('method', ['hsv', 'paper'])
def test_a_sweep_past_distractors_is_right_or_rejected(rendered, method):
    # Tracking must not lock onto a blob the tip passes or leaves behind.
    stamps = 1.0 + SWEEP_DT_S * np.arange(len(SWEEP))
    names = [n for n in DISTRACTORS if 'locus' in n or 'tip' in n or 'root' in n]
    _check_every_distractor(rendered, method, names, SWEEP, stamps, 'sweeps')


def test_without_the_gate_the_distractors_give_wrong_angles(renderer):
    # What the gate prevents (and what the tests above would see on the old code).
    params = EstimatorParameters(geometry_gate=False)
    image, _ = next(_frames({3.0: renderer.render(3.0).image}, [3.0],
                            DISTRACTORS['red box 70x40 top left']))
    assert abs(AngleEstimator(params).estimate(image).angle_rad - 3.0) > 1.0
