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

"""Geometry gate: which red and blue blobs can be the actuator's markers (no rclpy).

A blob of marker colour is only taken for a marker when the calibrated
geometry and the actuator's speed allow it (docs/estimator.md, "Geometry gate"):

- root (blue): within `root_tolerance_px` of the calibrated root; the nearest wins.
- tip (red): |theta| <= `max_angle_rad`; on the locus of tip positions of a
  constant-curvature arc of length L0 from the root along the base axis
  (`geometry.scalar_locus_residual`, eqs. 22-23) within `locus_tolerance_px`;
  within `max_rate_rad_s` * dt + `rate_margin_rad` of the last accepted
  angle (dt from the frame stamps).
- both: an area within a factor `max_area_ratio` of the reference (the
  calibrated one, else the last accepted marker's): a larger blob is the
  marker merged with something else or another object, a smaller one a
  partly hidden marker, and either centre would be off.
  Of several such candidates the one at the end of a visible body wins
  (`body_contrast`: the arc from the root to the candidate against its
  sides), if clearly; else the frame is ambiguous.

Without a calibration (L0 = 0, or a frame size other than the calibration's)
the gate keeps what needs no calibration: the angle range, the rate and
area limits, the body check, the root nearest the last accepted root, and
ambiguity refused.
A rejection raises EstimationError with a `kind` (REJECTION_KINDS).
"""

import math
from typing import List, NamedTuple, Optional, Tuple

import numpy as np

from . import geometry
from .markers import Blob
from .parameters import EstimatorParameters

#: kinds of rejected frames, for counting (EstimationError.kind)
REJECTION_KINDS = ('image', 'root_not_found', 'tip_not_found', 'root_off_calibration',
                   'off_locus', 'angle_range', 'too_fast', 'area', 'ambiguous', 'internal')
#: of several tip candidates, one wins when its body contrast is this many times the next one's
BODY_CONTRAST_RATIO = 2.0
#: ... and at least this [grey levels] (a body that stands out from its surroundings)
MIN_BODY_CONTRAST = 10.0
#: fractions of the arc where `body_contrast` samples the body
_BODY_FRACTIONS = np.linspace(0.3, 0.9, 13).tolist()


class EstimationError(ValueError):
    """The angle cannot be measured in this frame: the reason in the text, its `kind`."""

    def __init__(self, message: str, kind: str = 'tip_not_found'):
        super().__init__(message)
        self.kind = kind


class History(NamedTuple):
    """The last accepted frame: stamp [s] (or None), angle [rad], root, areas [px], body."""

    stamp_s: Optional[float]
    angle_rad: float
    root_px: Tuple[float, float]
    root_area_px: int
    tip_area_px: int
    body_contrast: float        # of the accepted tip (grey levels)


def _fmt(point) -> str:
    return f'({point[0]:.1f}, {point[1]:.1f})'


class GeometryGate:
    """Selects the root and tip markers among blobs of their colours; remembers the last frame."""

    def __init__(self, params: EstimatorParameters):
        self._p = params
        self._size = None
        self._calibrated = False
        self._status = 'no frame yet'
        self.reset()

    def reset(self) -> None:
        """Forget the last accepted frame (after a size change, a time jump, or on request)."""
        self._history: Optional[History] = None

    @property
    def history(self) -> Optional[History]:
        return self._history

    @property
    def calibrated(self) -> bool:
        """True when root, L0 and axis of the calibration apply to the current frame size."""
        return self._calibrated

    @property
    def status(self) -> str:
        """One line: what the gate checks for the current frame size, and why not more."""
        return self._status

    def set_frame_size(self, width: int, height: int) -> None:
        """Decide whether the calibration applies to frames of this size (pixels)."""
        p = self._p
        self._size = (width, height)
        cal = (p.calibration_width_px, p.calibration_height_px)
        size_ok = cal == (0, 0) or cal == (width, height)
        self._calibrated = p.geometry_gate and p.calibrated and size_ok
        if not p.geometry_gate:
            self._status = 'off (geometry_gate false): the largest blob of each colour is taken'
        elif not p.calibrated:
            self._status = ('uncalibrated (straight_length_px 0): angle range, rate and '
                            'ambiguity checks only')
        elif not size_ok:
            self._status = (f'uncalibrated: frame {width}x{height} px, calibration for '
                            f'{cal[0]}x{cal[1]} px: angle range, rate and ambiguity checks only')
        else:
            self._status = (f'calibrated: root {_fmt(p.root_px)} px, L0 '
                            f'{p.straight_length_px:.1f} px, axis {p.base_axis_rad:.3f} rad')
        self._locus_box = None
        if self._calibrated:
            pad = p.locus_tolerance_px + 2 * p.window_margin_px + p.coarse_step
            self._locus_box = geometry.locus_box_px(p.root_px, p.straight_length_px,
                                                    p.max_angle_rad, p.base_axis_rad, pad)

    def begin_frame(self, stamp_s: Optional[float]) -> None:
        """Forget the history when the stamps run backwards or repeat (a replay, a reset clock)."""
        h = self._history
        if h is not None and stamp_s is not None and h.stamp_s is not None \
                and stamp_s <= h.stamp_s:
            self.reset()

    # ---- search regions -------------------------------------------------------------
    def _clip(self, box):
        width, height = self._size
        x0, y0, x1, y1 = box
        return (max(0, int(math.floor(x0))), max(0, int(math.floor(y0))),
                min(width, int(math.ceil(x1)) + 1), min(height, int(math.ceil(y1)) + 1))

    def root_region(self) -> Tuple[int, int, int, int]:
        """(x0, y0, x1, y1) [px] where the root may be: the calibrated root's box, or all."""
        if not self._calibrated:
            return self._clip((0, 0, *self._size))
        p = self._p
        reach = p.root_tolerance_px + 2 * p.window_margin_px
        return self._clip((p.root_x_px - reach, p.root_y_px - reach,
                           p.root_x_px + reach, p.root_y_px + reach))

    def tip_region(self) -> Tuple[int, int, int, int]:
        """(x0, y0, x1, y1) [px] where the tip may be: the locus box, or everything."""
        if not self._calibrated:
            return self._clip((0, 0, *self._size))
        return self._clip(self._locus_box)

    # ---- the root -------------------------------------------------------------------
    def root_problem(self, blob: Blob) -> str:
        """'' if `blob` may be the root marker, else why not."""
        p = self._p
        if self._calibrated:
            off = math.dist(blob.centre_px, p.root_px)
            if off > p.root_tolerance_px:
                return (f'blue blob at {_fmt(blob.centre_px)} px is {off:.1f} px from the '
                        f'calibrated root {_fmt(p.root_px)} (root_tolerance_px '
                        f'{p.root_tolerance_px:g}): camera moved? recalibrate')
        if p.geometry_gate and not self._area_fits(blob.area_px, 0):
            return self._area_problem(f'blue blob at {_fmt(blob.centre_px)} px', blob.area_px,
                                      0)
        return ''

    def reference_area_px(self, marker: int) -> int:
        """Return the expected area [px] of the root (0) or tip (1): calibrated, else the last one.

        A fixed reference when calibrated: following the last frame would let
        a blob that merges with the marker little by little drift through.
        """
        p, h = self._p, self._history
        calibrated = (p.root_area_px, p.tip_area_px)[marker]
        if self._calibrated and calibrated > 0:
            return calibrated
        if h is not None:
            return (h.root_area_px, h.tip_area_px)[marker]
        return 0

    def _area_fits(self, area_px: int, marker: int) -> bool:
        reference = self.reference_area_px(marker)
        ratio = self._p.max_area_ratio
        return reference <= 0 or reference / ratio <= area_px <= reference * ratio

    def _area_problem(self, where: str, area_px: int, marker: int) -> str:
        if self._area_fits(area_px, marker):
            return ''
        reference = self.reference_area_px(marker)
        ratio = self._p.max_area_ratio
        what = 'merged with another object or not the marker' if area_px > reference \
            else 'partly hidden'
        return (f'{where} has {area_px} px against the expected {reference} px '
                f'(max_area_ratio {ratio:g}): {what}?')

    def select_root(self, blobs: List[Blob]) -> Blob:
        """Pick the root marker among the blue `blobs`; raise EstimationError when none fits."""
        if not blobs:
            where = ' near the calibrated root' if self._calibrated else ''
            raise EstimationError(f'blue root marker not found{where}', 'root_not_found')
        if not self._p.geometry_gate:
            return max(blobs, key=lambda b: b.area_px)
        problems = [self.root_problem(b) for b in blobs]
        fits = [b for b, problem in zip(blobs, problems) if not problem]
        if not fits:
            kind = 'root_off_calibration' if 'calibrated root' in problems[0] else 'area'
            raise EstimationError(problems[0], kind)
        if self._calibrated:
            return min(fits, key=lambda b: math.dist(b.centre_px, self._p.root_px))
        if self._history is not None:
            return min(fits, key=lambda b: math.dist(b.centre_px, self._history.root_px))
        if len(fits) > 1:
            raise EstimationError(
                f'{len(fits)} blue blobs and no calibration to tell the root by: '
                + ', '.join(_fmt(b.centre_px) for b in fits[:4]), 'ambiguous')
        return fits[0]

    # ---- the tip --------------------------------------------------------------------
    def tip_check(self, blob: Blob, root_px, stamp_s: Optional[float]) -> Tuple[float, str, str]:
        """(theta [rad], kind, problem) of a tip candidate; problem '' if it may be the tip."""
        p, h = self._p, self._history
        if self._calibrated:
            theta, residual = geometry.scalar_locus_residual(
                root_px, blob.centre_px, p.straight_length_px, p.base_axis_rad)
        else:
            theta = geometry.scalar_bending_angle(root_px, blob.centre_px, p.base_axis_rad)
            residual = 0.0
        if not p.geometry_gate:
            return theta, '', ''

        def where():   # the text only for a problem: most candidates are the tip
            return f'red blob at {_fmt(blob.centre_px)} px'
        if abs(theta) > p.max_angle_rad:
            return theta, 'angle_range', (f'{where()} gives {theta:.3f} rad, beyond '
                                          f'max_angle_rad {p.max_angle_rad:g}')
        if abs(residual) > p.locus_tolerance_px:
            return theta, 'off_locus', (
                f'{where()} lies {abs(residual):.1f} px off the locus of tips for L0 '
                f'{p.straight_length_px:.1f} px (locus_tolerance_px {p.locus_tolerance_px:g})')
        if not self._area_fits(blob.area_px, 1):
            return theta, 'area', self._area_problem(where(), blob.area_px, 1)
        limit = self._rate_limit_rad(stamp_s)
        if limit is not None and abs(theta - h.angle_rad) > limit:
            dt = stamp_s - h.stamp_s
            return theta, 'too_fast', (
                f'{where()} gives {theta:.3f} rad, {abs(theta - h.angle_rad):.3f} rad from the '
                f'last angle {dt:.3f} s before: faster than max_rate_rad_s '
                f'{p.max_rate_rad_s:g} (+ rate_margin_rad {p.rate_margin_rad:g})')
        return theta, '', ''

    def _rate_limit_rad(self, stamp_s):
        p, h = self._p, self._history
        if h is None or stamp_s is None or h.stamp_s is None or p.max_rate_rad_s <= 0:
            return None
        return p.max_rate_rad_s * (stamp_s - h.stamp_s) + p.rate_margin_rad

    def select_tip(self, blobs: List[Blob], root_px, stamp_s: Optional[float],
                   image: np.ndarray) -> Tuple[Blob, float]:
        """(tip blob, theta [rad]) among the red `blobs`; raises EstimationError when none fits.

        `image` (HxWx3) is only read when several blobs fit: the one at the
        end of a visible body wins (`body_contrast`).
        """
        if not blobs:
            where = ' near the locus of tip positions' if self._calibrated else ''
            raise EstimationError(f'red tip marker not found{where}', 'tip_not_found')
        if not self._p.geometry_gate:
            best = max(blobs, key=lambda b: b.area_px)
            return best, self.tip_check(best, root_px, stamp_s)[0]
        checks = [self.tip_check(b, root_px, stamp_s) for b in blobs]
        fits = [(b, theta) for b, (theta, _, problem) in zip(blobs, checks) if not problem]
        if not fits:
            order = ('too_fast', 'area', 'off_locus', 'angle_range')
            kind, problem = min(((k, pr) for _, k, pr in checks), key=lambda c: order.index(c[0]))
            more = f' (and {len(blobs) - 1} other red blobs)' if len(blobs) > 1 else ''
            raise EstimationError(problem + more, kind)
        if len(fits) == 1:
            return fits[0]
        scores = [self.body_contrast(image, root_px, b) for b, _ in fits]
        ranked = sorted(zip(scores, range(len(fits))), reverse=True)
        (best, i), (runner_up, _) = ranked[0], ranked[1]
        if best >= MIN_BODY_CONTRAST and best >= BODY_CONTRAST_RATIO * runner_up:
            return fits[i]
        listing = ', '.join(f'{theta:.3f} rad at {_fmt(b.centre_px)} (body {score:.0f})'
                            for (b, theta), score in list(zip(fits, scores))[:4])
        raise EstimationError(f'{len(fits)} red blobs fit the geometry and no single one ends '
                              f'a visible body: {listing}', 'ambiguous')

    def body_contrast(self, image: np.ndarray, root_px, blob: Blob) -> float:
        """`body_contrast` of the arc from the root to `blob`, offset by the marker's diameter."""
        offset = max(3.0, 2.0 * math.sqrt(max(blob.area_px, 1) / math.pi))
        return body_contrast(image, root_px, blob.centre_px, self._p.base_axis_rad, offset)

    # ---- after a measured frame -------------------------------------------------------
    def accept(self, root: Blob, tip: Blob, angle_rad: float, stamp_s: Optional[float],
               body: float) -> None:
        """Remember a measured frame (angle [rad], stamp [s] or None, body contrast)."""
        self._history = History(stamp_s, angle_rad, tuple(root.centre_px), root.area_px,
                                tip.area_px, body)


def body_contrast(image: np.ndarray, root_px, tip_px, base_axis_rad: float,
                  offset_px: float) -> float:
    """How much the arc root -> tip stands out from its sides [grey levels]: the body's there.

    The constant-curvature arc leaving `root_px` along the base axis and
    ending at `tip_px` (its angle from eq. (23), its length from the chord,
    `geometry.scalar_chord_length_ratio`) is sampled at 30..90 % of its length;
    each sample's grey level (mean of the channels) is compared with the two
    points `offset_px` to either side (along the arc's normal). The median
    over the samples of the mean absolute difference is large when the
    actuator's body lies on the arc and small when the arc crosses
    background (a stray blob of marker colour). Samples outside the image
    count as 0.
    """
    # Scalar arithmetic (this runs on every tracked frame, where the caches are cold:
    # docs/latency.md): eq. (23) and `geometry.scalar_arc_tip` sample by sample,
    # then one fancy index for all 3 x 13 pixels.
    along, lateral = geometry.scalar_chord(root_px, tip_px, base_axis_rad)
    theta = 2.0 * math.atan2(lateral, along)
    ratio = geometry.scalar_chord_length_ratio(theta)
    length = math.hypot(along, lateral) / ratio if ratio > 1e-9 else 0.0
    height, width = image.shape[:2]
    points = []   # (x, y) of sample k's centre, then its two sides
    for fraction in _BODY_FRACTIONS:
        # The arc's first part is an arc of length l f bent by theta f.
        phi = theta * fraction
        x, y = geometry.scalar_arc_tip(root_px, phi, length * fraction, base_axis_rad)
        nx, ny = -math.sin(base_axis_rad + phi) * offset_px, \
            math.cos(base_axis_rad + phi) * offset_px
        points.extend(((x, y), (x + nx, y + ny), (x - nx, y - ny)))
    cells = [(round(y), round(x)) for x, y in points]   # half to even, as np.rint
    inside = [i for i, (y, x) in enumerate(cells) if 0 <= x < width and 0 <= y < height]
    values = [0] * len(cells)   # samples outside the image count as 0
    if inside:
        rows, cols = zip(*(cells[i] for i in inside))
        sums = image[list(rows), list(cols)].sum(axis=1, dtype=np.int32).tolist()
        for i, value in zip(inside, sums):
            values[i] = value
    sides = sorted(abs(values[3 * k] - values[3 * k + 1]) + abs(values[3 * k] - values[3 * k + 2])
                   for k in range(len(_BODY_FRACTIONS)))
    # Median over the samples; sums of 3 channels and 2 sides -> mean grey difference.
    return sides[len(sides) // 2] / 6.0
