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

"""Fixtures of the angle_estimator tests: synthetic marker images drawn with OpenCV."""

import numpy as np
import pytest

SHIFT = 4  # cv2 sub-pixel bits: centres drawn to 1/16 px


def _fixed(point):
    return (int(round(point[0] * (1 << SHIFT))), int(round(point[1] * (1 << SHIFT))))


def draw_markers(root_px, tip_px, radius_px=9.0, size=(480, 640), background=(190, 190, 190),
                 body=None, red=(220, 30, 30), blue=(30, 40, 210), specks=0, seed=0):
    """RGB image with a blue disc at root_px and a red disc at tip_px (anti-aliased).

    `body` (list of points) draws a thick grey polyline under the markers;
    `specks` adds that many single-pixel red and blue dots (salt noise).
    """
    import cv2
    image = np.empty(size + (3,), np.uint8)
    image[:] = background
    if body is not None:
        pts = np.array([_fixed(p) for p in body], np.int32).reshape(-1, 1, 2)
        cv2.polylines(image, [pts], False, (120, 110, 100), 12, cv2.LINE_AA, SHIFT)
    r = int(round(radius_px * (1 << SHIFT)))
    cv2.circle(image, _fixed(root_px), r, blue, -1, cv2.LINE_AA, SHIFT)
    cv2.circle(image, _fixed(tip_px), r, red, -1, cv2.LINE_AA, SHIFT)
    if specks:
        rng = np.random.default_rng(seed)
        for colour in (red, blue):
            ys = rng.integers(0, size[0], specks)
            xs = rng.integers(0, size[1], specks)
            image[ys, xs] = colour
    return image


@pytest.fixture
def draw():
    return draw_markers
