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

"""Bending angle and radius of curvature from the two marker centres (eqs. 22-23).

Image frame: x right, y down, pixels. The straight actuator leaves the root
(blue marker) along the base axis a = (cos beta, sin beta); the lateral
direction is b = (-sin beta, cos beta). A constant-curvature arc of length
L0 and angle theta ends at
    tip = root + a * sin(theta) / kappa + b * (1 - cos(theta)) / kappa,
kappa = theta / L0, so the chord root -> tip makes the angle theta / 2 with
the axis. The paper's (x, y) of Figure 11 are the tip's position measured
from the straight tip position: x = chord.b (lateral), y = L0 - chord.a
(towards the root). See docs/estimator.md for the derivation.
"""

import math
import numpy as np

#: default base axis: the actuator points UP in the image
DEFAULT_BASE_AXIS_RAD = -math.pi / 2


def axis_vectors(base_axis_rad: float):
    """Return unit vectors (a, b) of the base axis and the lateral direction (image frame)."""
    a = np.array([math.cos(base_axis_rad), math.sin(base_axis_rad)])
    b = np.array([-math.sin(base_axis_rad), math.cos(base_axis_rad)])
    return a, b


def arc_tip_px(root_px, angle_rad, length_px: float,
               base_axis_rad: float = DEFAULT_BASE_AXIS_RAD):
    """Tip position [px] of a constant-curvature arc of length L0 bent by theta (forward model).

    tip = root + a sin(theta) / kappa + b (1 - cos(theta)) / kappa, kappa = theta / L0;
    the straight line at theta = 0. Vectorised over angle_rad.
    """
    theta = np.asarray(angle_rad, dtype=float)
    a, b = axis_vectors(base_axis_rad)
    small = np.abs(theta) < 1e-9
    safe = np.where(small, 1.0, theta)
    along = np.where(small, length_px, length_px * np.sin(safe) / safe)
    lateral = np.where(small, length_px * theta / 2.0, length_px * (1.0 - np.cos(safe)) / safe)
    root = np.asarray(root_px, dtype=float)
    return root + along[..., None] * a + lateral[..., None] * b


def scalar_chord(root_px, tip_px, base_axis_rad: float = DEFAULT_BASE_AXIS_RAD):
    """Return (chord.a, chord.b) [px] of one root -> tip pair, as floats.

    The functions `scalar_*` work on one candidate, written with `math`: the
    estimator calls them a few times per frame, where a frame meets cold
    caches (docs/latency.md, "What a pause costs") and a dozen numpy calls on
    0-d arrays cost ten times the arithmetic. test_est_geometry checks each
    against a vectorised numpy reference of the same formula.
    """
    dx, dy = float(tip_px[0]) - float(root_px[0]), float(tip_px[1]) - float(root_px[1])
    c, s = math.cos(base_axis_rad), math.sin(base_axis_rad)
    return dx * c + dy * s, -dx * s + dy * c


def scalar_chord_length_ratio(angle_rad: float) -> float:
    """Return |chord| / L0 of an arc bent by theta: 2 sin(theta / 2) / theta (1 at theta = 0)."""
    half = 0.5 * angle_rad
    return math.sin(half) / half if half != 0.0 else 1.0


def scalar_locus_residual(root_px, tip_px, length_px: float,
                          base_axis_rad: float = DEFAULT_BASE_AXIS_RAD):
    """Return (theta [rad], residual [px]) of a tip candidate against the arc model's locus.

    theta is eq. (23) of the candidate; on an arc of length L0 whose end makes
    that theta the chord is L0 * 2 sin(theta/2) / theta long (eq. (22) with
    R = L0 / theta: |chord| = 2 R sin(theta/2)). The residual is the
    candidate's chord length minus that: 0 on the locus of tips the model
    allows, and its absolute value bounds the candidate's distance from the
    locus point of the same theta (both lie on the chord's ray).
    """
    along, lateral = scalar_chord(root_px, tip_px, base_axis_rad)
    theta = 2.0 * math.atan2(lateral, along)
    return theta, math.hypot(along, lateral) - length_px * scalar_chord_length_ratio(theta)


def scalar_bending_angle(root_px, tip_px, base_axis_rad: float = DEFAULT_BASE_AXIS_RAD) -> float:
    """Return the bending angle theta [rad] from the root and tip centres [px], eq. (23).

    theta = 2 * atan2(chord.b, chord.a): the paper's
    2 * acos((L0 - y) / sqrt(x^2 + (L0 - y)^2)) with a signed lateral offset,
    so it is valid for either bending direction, in (-2 pi, 2 pi], and needs
    no L0. Positive theta bends towards +b.
    """
    along, lateral = scalar_chord(root_px, tip_px, base_axis_rad)
    return 2.0 * math.atan2(lateral, along)


def scalar_arc_tip(root_px, angle_rad: float, length_px: float,
                   base_axis_rad: float = DEFAULT_BASE_AXIS_RAD):
    """`arc_tip_px` of one angle: (x, y) [px] of the end of an arc of length L0 bent by theta."""
    c, s = math.cos(base_axis_rad), math.sin(base_axis_rad)
    if abs(angle_rad) < 1e-9:   # straight, to first order (as arc_tip_px)
        along, lateral = length_px, length_px * angle_rad / 2.0
    else:
        half = math.sin(0.5 * angle_rad)
        along = length_px * math.sin(angle_rad) / angle_rad
        lateral = length_px * 2.0 * half * half / angle_rad   # L0 (1 - cos theta) / theta
    return (float(root_px[0]) + along * c - lateral * s,
            float(root_px[1]) + along * s + lateral * c)


def scalar_radius_of_curvature(root_px, tip_px,
                               base_axis_rad: float = DEFAULT_BASE_AXIS_RAD) -> float:
    """`radius_of_curvature_px` of one pair [px]: inf with the sign of +0 when straight."""
    along, lateral = scalar_chord(root_px, tip_px, base_axis_rad)
    square = along * along + lateral * lateral
    if lateral == 0.0:
        return math.copysign(math.inf, lateral) if square else math.nan
    return square / (2.0 * lateral)


def locus_box_px(root_px, length_px: float, max_angle_rad: float,
                 base_axis_rad: float = DEFAULT_BASE_AXIS_RAD, pad_px: float = 0.0):
    """(x0, y0, x1, y1) [px] bounding the tip locus for |theta| <= max_angle_rad, grown by pad_px.

    The locus is `arc_tip_px` over the angle range, sampled every <= 0.005 rad;
    since |d tip / d theta| <= L0 / 2 (at theta = 0), the extremes lie within
    L0 * 0.005 / 4 px of a sample, and the box is grown by that much too.
    """
    count = int(math.ceil(400 * max_angle_rad)) + 1
    theta = np.linspace(-max_angle_rad, max_angle_rad, count)
    points = arc_tip_px(root_px, theta, length_px, base_axis_rad)
    pad = pad_px + length_px * (theta[1] - theta[0]) / 4.0
    low = points.min(axis=0) - pad
    high = points.max(axis=0) + pad
    return float(low[0]), float(low[1]), float(high[0]), float(high[1])


def calibrate_from_markers(root_px, tip_px):
    """(base_axis_rad, straight_length_px) from the marker centres of a zero-pressure image.

    At theta = 0 the chord lies along the base axis with length L0.
    Raises ValueError when the two centres coincide.
    """
    d = np.asarray(tip_px, dtype=float) - np.asarray(root_px, dtype=float)
    length = float(math.hypot(d[0], d[1]))
    if not length > 0.0:
        raise ValueError(f'root {tuple(root_px)} and tip {tuple(tip_px)} coincide: '
                         'cannot find the base axis')
    return float(math.atan2(d[1], d[0])), length
