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

"""AngleEstimator: bending angle [rad] of the actuator from one colour image (no rclpy).

The blue root marker and the red tip marker are found (method 'hsv' or
'paper'), the geometry gate (gate.py) decides which blobs of those colours
can be the markers, and the angle follows from their centres by eq. (23)
(`geometry.scalar_bending_angle`).

The 'hsv' method first looks where each marker is expected (tracking: a
window around the previous root, and around the tip moved on by its last
velocity) at full resolution; when that fails it searches the region the
gate allows (the calibrated root's box, the locus box of the tip) decimated
by `coarse_step` and refines each candidate in a full-resolution window.

Any failure (a marker missing, a rejected candidate, an image of a new size
or anything unexpected) resets the tracking, so the next good frame is
measured from scratch; the gate's memory of the last accepted frame (angle,
stamp, areas) is kept until the frame size changes, the stamps run
backwards or `reset()` is called.
"""

import math
from typing import Dict, NamedTuple, Optional, Tuple

import cv2
import numpy as np

from . import geometry
from .gate import REJECTION_KINDS, EstimationError, GeometryGate
from .image_conversion import ColourView
from .markers import (Blob, Component, MarkerNotFoundError, components, decimate, grey_image,
                      hsv_blobs_coarse, hsv_components, mask_centroid, paper_centroid,
                      paper_mask, weighted_centre)
from .parameters import METHODS, EstimatorParameters

__all__ = ['AngleEstimator', 'Estimate', 'EstimationError', 'EstimatorParameters',
           'FrameStats', 'METHODS', 'REJECTION_KINDS']

#: a search region up to this many pixels is searched at full resolution directly
_DIRECT_SEARCH_PX = 96 * 96
#: at most this many coarse candidates per marker are refined (nearest the locus first)
_MAX_REFINED = 8
#: a tracked tip whose body contrast falls below this fraction of the last one is searched for
_TRACK_BODY_FRACTION = 0.75
#: 'paper' with the gate: the chosen blob's box grown by this [px] holds its pixels
_PAPER_GROW_PX = 2


class Estimate(NamedTuple):
    """One measurement: angle [rad], marker centres (x, y) [px], radius R [px], blob areas."""

    angle_rad: float
    root_px: Tuple[float, float]
    tip_px: Tuple[float, float]
    radius_px: float
    root_area_px: int
    tip_area_px: int


class FrameStats(NamedTuple):
    """Frames measured and rejected since the estimator was made, rejections by kind."""

    measured: int
    rejected: int
    rejected_by_kind: Dict[str, int]
    last_rejection: str


class _Track(NamedTuple):
    """Where a marker was in the last measured frame, and how fast it moved [px/s or px/frame]."""

    bbox: Tuple[int, int, int, int]
    centre_px: Tuple[float, float]
    velocity: Optional[Tuple[float, float]]
    stamp_s: Optional[float]


class AngleEstimator:
    """Bending angle from images; holds the tracking windows and the gate's last frame."""

    def __init__(self, params: Optional[EstimatorParameters] = None):
        self._params = params or EstimatorParameters()
        k = self._params.morph_kernel_px
        self._kernel = (cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k))
                        if k >= 2 else None)
        self._gate = GeometryGate(self._params)
        self._shape = None
        self._measured = 0
        self._rejected: Dict[str, int] = {kind: 0 for kind in REJECTION_KINDS}
        self._last_rejection = ''
        self._tracks = [None, None]  # blue (root), red (tip)

    @property
    def params(self) -> EstimatorParameters:
        return self._params

    @property
    def gate_status(self) -> str:
        """What the geometry gate checks for the current frame size (one line)."""
        return self._gate.status

    @property
    def stats(self) -> FrameStats:
        return FrameStats(self._measured, sum(self._rejected.values()), dict(self._rejected),
                          self._last_rejection)

    def reset(self) -> None:
        """Forget the previous frames: tracking windows and the gate's last accepted frame."""
        self._tracks = [None, None]
        self._gate.reset()

    def reject(self, reason: str, kind: str = 'image') -> None:
        """Count a frame that failed before `estimate` (e.g. its message could not be read).

        Resets the tracking like every other failure, so the next good frame
        is measured from scratch.
        """
        self._tracks = [None, None]
        kind = kind if kind in self._rejected else 'internal'
        self._rejected[kind] += 1
        self._last_rejection = reason

    def estimate(self, image: np.ndarray, order: str = 'rgb',
                 stamp_s: Optional[float] = None) -> Estimate:
        """Angle of the actuator in `image` (HxWx3 uint8, channel order 'rgb' or 'bgr').

        `stamp_s` is the frame's capture time [s] (the message header stamp):
        the gate's rate limit uses the interval since the last measured frame
        (None: no rate limit for this frame). Raises EstimationError (a
        ValueError) with the reason and its `kind` when the frame cannot be
        measured: not an HxWx3 uint8 image, a marker missing, or no blob the
        geometry gate accepts.
        """
        self._tip_body = None  # body contrast of the tip, when tracking measured it
        try:
            image = self._check(image, order, stamp_s)
            self._begin(image.shape, stamp_s)
            if self._params.method == 'paper':
                root, tip, angle = self._find_paper(image, order, stamp_s)
            else:
                root, tip, angle = self._find_hsv(image, order, stamp_s)
        except EstimationError as exc:
            self.reject(str(exc), exc.kind)
            raise
        except MarkerNotFoundError as exc:
            error = EstimationError(str(exc), 'tip_not_found' if 'red' in str(exc)
                                    else 'root_not_found')
            self.reject(str(error), error.kind)
            raise error from exc
        except Exception as exc:  # noqa: BLE001 -- any failure must reset and be reported
            error = EstimationError(f'unexpected {type(exc).__name__}: {exc}', 'internal')
            self.reject(str(error), error.kind)
            raise error from exc
        if self._params.geometry_gate:
            body = self._tip_body
            if body is None:
                body = self._gate.body_contrast(image, root.centre_px, tip)
            self._gate.accept(root, tip, angle, stamp_s, body)
        self._update_tracks(root, tip, stamp_s)
        self._measured += 1
        radius = geometry.scalar_radius_of_curvature(root.centre_px, tip.centre_px,
                                                     self._params.base_axis_rad)
        return Estimate(angle, tuple(map(float, root.centre_px)),
                        tuple(map(float, tip.centre_px)), radius, root.area_px, tip.area_px)

    def estimate_view(self, view: ColourView, stamp_s: Optional[float] = None) -> Estimate:
        """`estimate` of an `image_conversion.image_view` result."""
        return self.estimate(view.pixels, view.order, stamp_s)

    # ---- frame bookkeeping --------------------------------------------------------------
    @staticmethod
    def _check(image, order, stamp_s):
        image = np.asarray(image)
        if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
            raise EstimationError(f'expected an HxWx3 uint8 image, got shape {image.shape} '
                                  f'dtype {image.dtype}', 'image')
        if image.shape[0] == 0 or image.shape[1] == 0:
            raise EstimationError(f'empty image {image.shape[1]}x{image.shape[0]}', 'image')
        if order not in ('rgb', 'bgr'):
            raise EstimationError(f"order must be 'rgb' or 'bgr', got {order!r}", 'image')
        if stamp_s is not None and not math.isfinite(stamp_s):
            raise EstimationError(f'stamp_s must be finite, got {stamp_s!r}', 'image')
        return image

    def _begin(self, shape, stamp_s):
        if shape[:2] != self._shape:
            # A new frame size: windows and remembered positions mean nothing any more.
            self._shape = shape[:2]
            self.reset()
            self._gate.set_frame_size(shape[1], shape[0])
        self._gate.begin_frame(stamp_s)

    def _update_tracks(self, root: Blob, tip: Blob, stamp_s):
        for i, blob in enumerate((root, tip)):
            old = self._tracks[i]
            velocity = None
            if old is not None:
                if stamp_s is not None and old.stamp_s is not None and stamp_s > old.stamp_s:
                    dt = stamp_s - old.stamp_s
                elif stamp_s is None and old.stamp_s is None:
                    dt = 1.0  # no stamps: per frame
                else:
                    dt = None
                if dt:
                    velocity = ((blob.centre_px[0] - old.centre_px[0]) / dt,
                                (blob.centre_px[1] - old.centre_px[1]) / dt)
            self._tracks[i] = _Track(blob.bbox, tuple(blob.centre_px), velocity, stamp_s)

    # ---- paper (§3.1) ---------------------------------------------------------------------
    def _find_paper(self, image, order, stamp_s):
        p, gate = self._params, self._gate
        if not p.geometry_gate:
            # The six steps as printed: the centroid of every pixel over the threshold.
            grey = grey_image(image, order)
            root = paper_centroid(image, order, 'blue', p.paper_threshold, grey)
            tip = paper_centroid(image, order, 'red', p.paper_threshold, grey)
            return root, tip, gate.tip_check(tip, root.centre_px, stamp_s)[0]
        # Steps 1-5 inside the regions the gate allows, per connected group of pixels.
        boxes = (gate.root_region(), gate.tip_region())
        x0, y0 = min(b[0] for b in boxes), min(b[1] for b in boxes)
        x1, y1 = max(b[2] for b in boxes), max(b[3] for b in boxes)
        region = np.ascontiguousarray(image[y0:y1, x0:x1])
        grey = grey_image(region, order)
        channels = cv2.split(region)
        found = []
        for colour, (bx0, by0, bx1, by1) in zip(('blue', 'red'), boxes):
            mask = paper_mask(region, order, colour, p.paper_threshold, grey, channels)
            sub = mask[by0 - y0:by1 - y0, bx0 - x0:bx1 - x0]
            found.append((mask, self._mask_blobs(sub, (bx0, by0))))
        root = self._paper_centre(gate.select_root(found[0][1]), found[0][0], (x0, y0))
        tip, _ = gate.select_tip(found[1][1], root.centre_px, stamp_s, image)
        tip = self._paper_centre(tip, found[1][0], (x0, y0))
        angle, kind, problem = gate.tip_check(tip, root.centre_px, stamp_s)
        if problem:
            raise EstimationError(problem, kind)
        return root, tip, angle

    def _mask_blobs(self, mask, offset):
        """Blobs of a full-resolution mask, found on the mask decimated by coarse_step first."""
        p = self._params
        step = p.coarse_step
        if step == 1 or mask.size <= _DIRECT_SEARCH_PX:
            return [b for b, _ in components(mask, p.min_blob_area_px, offset)[1]]
        rough = components(decimate(mask, step), max(1, p.min_blob_area_px // 2), (0, 0),
                           step)[1]
        if not rough:
            return [b for b, _ in components(mask, p.min_blob_area_px, offset)[1]]
        found = {}
        reach = step + p.window_margin_px
        height, width = mask.shape
        for blob, _ in rough[:_MAX_REFINED]:
            bx, by, bw, bh = blob.bbox
            x0, y0 = max(0, bx - reach), max(0, by - reach)
            x1, y1 = min(width, bx + bw + reach), min(height, by + bh + reach)
            for fine, _ in components(mask[y0:y1, x0:x1], p.min_blob_area_px,
                                      (offset[0] + x0, offset[1] + y0))[1]:
                found.setdefault(fine.bbox, fine)
        return list(found.values())

    def _paper_centre(self, blob: Blob, mask, offset):
        """Step 4 on the chosen blob: the centroid of the mask around it (rim fragments too)."""
        m = _PAPER_GROW_PX
        bx, by, bw, bh = blob.bbox
        h, w = mask.shape
        x0, y0 = max(0, bx - offset[0] - m), max(0, by - offset[1] - m)
        x1, y1 = min(w, bx - offset[0] + bw + m), min(h, by - offset[1] + bh + m)
        centre, _ = mask_centroid(mask[y0:y1, x0:x1], (offset[0] + x0, offset[1] + y0))
        return blob._replace(centre_px=centre)

    # ---- hsv -------------------------------------------------------------------------------
    def _find_hsv(self, image, order, stamp_s):
        p, gate = self._params, self._gate
        root = None
        if p.track and self._tracks[0] is not None:
            root = self._tracked(image, order, 0, stamp_s, None)
        if root is None:
            found = self._search(image, order, 0, gate.root_region(), None)
            root = self._pick(found, gate.select_root([c.blob for c in found]))
        root = self._centred(root, order, 'blue')
        tip = None
        if p.track and self._tracks[1] is not None:
            tip = self._tracked(image, order, 1, stamp_s, root.blob.centre_px)
        if tip is None:
            found = self._search(image, order, 1, gate.tip_region(), root.blob.centre_px)
            blob, _ = gate.select_tip([c.blob for c in found], root.blob.centre_px, stamp_s,
                                      image)
            tip = self._pick(found, blob)
        tip = self._centred(tip, order, 'red')
        # The gate judged the plain centroid; measure (and re-check) the sub-pixel one.
        angle, kind, problem = gate.tip_check(tip.blob, root.blob.centre_px, stamp_s)
        if problem:
            raise EstimationError(problem, kind)
        return root.blob, tip.blob, angle

    @staticmethod
    def _pick(found, blob):
        return next(c for c in found if c.blob is blob)

    def _centred(self, component: Component, order, colour) -> Component:
        p = self._params
        centre = weighted_centre(component, order, colour, p.intensity_weighted, p.weight_floor)
        return component._replace(blob=component.blob._replace(centre_px=centre))

    def _ranges(self, i):
        return self._params.blue_range if i == 0 else self._params.red_range

    def _window(self, image, order, i, box, margin):
        """Components of marker i in a full-resolution window around `box` (x, y, w, h)."""
        height, width = image.shape[:2]
        x, y, w, h = box
        x0, y0 = max(0, int(x - margin)), max(0, int(y - margin))
        x1, y1 = min(width, int(math.ceil(x + w + margin))), \
            min(height, int(math.ceil(y + h + margin)))
        if x1 <= x0 or y1 <= y0:
            return [], (x0, y0, x1, y1)
        return hsv_components(image[y0:y1, x0:x1], order, self._ranges(i),
                              self._params.min_blob_area_px, self._kernel, (x0, y0)), \
            (x0, y0, x1, y1)

    def _tracked(self, image, order, i, stamp_s, root_px) -> Optional[Component]:
        """Find the marker in the window where it is expected, or None (then: search)."""
        p, track = self._params, self._tracks[i]
        dx = dy = 0.0
        if track.velocity is not None:
            if stamp_s is not None and track.stamp_s is not None:
                steps = stamp_s - track.stamp_s
            else:
                steps = 1.0
            dx, dy = track.velocity[0] * steps, track.velocity[1] * steps
        x, y, w, h = track.bbox
        # Uncertainty grows with the motion: half the predicted displacement on top.
        margin = p.window_margin_px + 0.5 * math.hypot(dx, dy)
        found, (x0, y0, x1, y1) = self._window(image, order, i, (x + dx, y + dy, w, h), margin)
        height, width = image.shape[:2]
        fits = []
        for c in found:
            if i == 0:
                ok = not self._gate.root_problem(c.blob) if p.geometry_gate else True
            else:
                ok = not self._gate.tip_check(c.blob, root_px, stamp_s)[2]
            if ok:
                fits.append(c)
        if not p.geometry_gate and fits:
            fits = [max(fits, key=lambda c: c.blob.area_px)]
        if len(fits) != 1:
            return None
        bx, by, bw, bh = fits[0].blob.bbox
        touches = ((bx <= x0 and x0 > 0) or (by <= y0 and y0 > 0)
                   or (bx + bw >= x1 and x1 < width) or (by + bh >= y1 and y1 < height))
        if touches:
            return None  # it may reach outside the window: search again
        history = self._gate.history
        if i == 1 and p.geometry_gate and history is not None:
            # A red blob left where the tip was (the tip moved on) has no body behind it.
            body = self._gate.body_contrast(image, root_px, fits[0].blob)
            if body < _TRACK_BODY_FRACTION * history.body_contrast:
                return None
            self._tip_body = body
        return fits[0]

    def _search(self, image, order, i, region, root_px):
        """Every candidate of marker i in `region` (x0, y0, x1, y1), at full resolution."""
        p = self._params
        x0, y0, x1, y1 = region
        step = p.coarse_step
        if x1 <= x0 or y1 <= y0:
            return []
        if step == 1 or (x1 - x0) * (y1 - y0) <= _DIRECT_SEARCH_PX:
            return self._full(image, order, i, region)
        # Lenient at coarse resolution (a blob's area is only known to ~1 coarse pixel).
        (rough,) = hsv_blobs_coarse(image[y0:y1, x0:x1], order, [self._ranges(i)], step,
                                    max(1, p.min_blob_area_px // 2), (x0, y0))
        if not rough:
            return self._full(image, order, i, region)
        if i == 1 and self._gate.calibrated and len(rough) > 1:
            # Refine the candidates nearest the locus first (a cap bounds the cost).
            rough.sort(key=lambda b: abs(geometry.scalar_locus_residual(
                root_px, b.centre_px, p.straight_length_px, p.base_axis_rad)[1]))
        found, seen = [], set()
        for blob in rough[:_MAX_REFINED]:
            for c in self._window(image, order, i, blob.bbox, step + p.window_margin_px)[0]:
                key = c.blob.bbox
                if key not in seen:
                    seen.add(key)
                    found.append(c)
        return found

    def _full(self, image, order, i, region):
        """Candidates of marker i in `region` at full resolution; 'too small' named as such."""
        p = self._params
        x0, y0, x1, y1 = region
        found = hsv_components(image[y0:y1, x0:x1], order, self._ranges(i), 1, self._kernel,
                               (x0, y0))
        big = [c for c in found if c.blob.area_px >= p.min_blob_area_px]
        if found and not big:
            name = 'blue root' if i == 0 else 'red tip'
            largest = max(c.blob.area_px for c in found)
            raise MarkerNotFoundError(f'{name} marker too small: largest blob {largest} px '
                                      f'< min_blob_area_px {p.min_blob_area_px}')
        return big
