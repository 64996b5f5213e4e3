"""AngleEstimator: bending angle [rad] of the actuator from one colour image (no rclpy).

The red tip marker and the blue root marker are found (method 'hsv' or
'paper'), and the angle follows from their centres by eq. (23)
(`geometry.bending_angle_rad`). The 'hsv' method first looks near where the
markers were in the previous frame (a small window at full resolution);
when that fails, it searches the whole image decimated by `coarse_step`
and then refines in a window at full resolution. `reset()` forgets the
previous frame.
"""

import dataclasses
import math
from dataclasses import dataclass
from typing import NamedTuple, Optional, Tuple

import cv2
import numpy as np

from . import geometry
from .image_conversion import ColourView
from .markers import (Blob, HsvRange, MarkerNotFoundError, grey_image, hsv_blob,
                      hsv_blobs_coarse, paper_centroid)

METHODS = ('hsv', 'paper')


class EstimationError(ValueError):
    """The angle cannot be measured in this image (reason in the text)."""


@dataclass(frozen=True)
class EstimatorParameters:
    """Settings of the estimator; every field is also a node parameter of the same name.

    Hues are OpenCV's 0..179; a range with hue_min > hue_max wraps through 0
    (red). Saturation and value minima are 0..255.
    """

    method: str = 'hsv'
    base_axis_rad: float = geometry.DEFAULT_BASE_AXIS_RAD
    straight_length_px: float = 0.0  # L0; 0 = unknown (then no plausibility check)
    max_chord_ratio: float = 1.25    # reject when |chord| > ratio * L0 (wrong blobs)
    red_hue_min: int = 170
    red_hue_max: int = 10
    red_sat_min: int = 100
    red_val_min: int = 50
    blue_hue_min: int = 100
    blue_hue_max: int = 130
    blue_sat_min: int = 100
    blue_val_min: int = 50
    min_blob_area_px: int = 20
    morph_kernel_px: int = 3         # 0 or 1 = no morphological clean-up
    intensity_weighted: bool = True
    weight_floor: int = 40           # colour excess [levels] below which a pixel weighs 0
    coarse_step: int = 4             # decimation of the coarse search (1 = none)
    window_margin_px: int = 8
    track: bool = True
    paper_threshold: int = 50        # 'paper': channel - grey > threshold [levels]

    def __post_init__(self):
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            kind = type(field.default)
            if kind is float:
                ok = isinstance(value, (int, float, np.integer, np.floating)) \
                    and not isinstance(value, bool)
            elif kind is int:
                ok = isinstance(value, (int, np.integer)) and not isinstance(value, bool)
            else:
                ok = isinstance(value, kind)
            if not ok:
                raise ValueError(f'{field.name} must be of type {kind.__name__}, got {value!r}')
        if self.method not in METHODS:
            raise ValueError(f'method must be one of {", ".join(METHODS)}, got {self.method!r}')
        for name in ('base_axis_rad', 'straight_length_px', 'max_chord_ratio'):
            value = getattr(self, name)
            if not math.isfinite(value):
                raise ValueError(f'{name} must be finite, got {value!r}')
        if self.straight_length_px < 0:
            raise ValueError(f'straight_length_px must be >= 0, got {self.straight_length_px!r}')
        if self.max_chord_ratio < 1.0:
            raise ValueError(f'max_chord_ratio must be >= 1, got {self.max_chord_ratio!r}')
        for marker in ('red', 'blue'):
            for key, high in (('hue_min', 179), ('hue_max', 179), ('sat_min', 255),
                              ('val_min', 255)):
                name = f'{marker}_{key}'
                value = getattr(self, name)
                if not 0 <= value <= high:
                    raise ValueError(f'{name} must be in [0, {high}], got {value!r}')
        if self.blue_hue_min > self.blue_hue_max:
            raise ValueError(f'blue_hue_min {self.blue_hue_min} > blue_hue_max '
                             f'{self.blue_hue_max}: only the red range may wrap through 0')
        checks = (('min_blob_area_px', 1, 10**6), ('morph_kernel_px', 0, 31),
                  ('coarse_step', 1, 16), ('window_margin_px', 1, 200),
                  ('paper_threshold', 0, 254), ('weight_floor', 0, 254))
        for name, low, high in checks:
            value = getattr(self, name)
            if not low <= value <= high:
                raise ValueError(f'{name} must be in [{low}, {high}], got {value!r}')

    def replace(self, **changes) -> 'EstimatorParameters':
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @property
    def red_range(self) -> HsvRange:
        return HsvRange(self.red_hue_min, self.red_hue_max, self.red_sat_min, self.red_val_min)

    @property
    def blue_range(self) -> HsvRange:
        return HsvRange(self.blue_hue_min, self.blue_hue_max, self.blue_sat_min,
                        self.blue_val_min)


class Estimate(NamedTuple):
    """One measurement: angle [rad], marker centres (x, y) [px], radius R [px], blob areas."""

    angle_rad: float
    root_px: Tuple[float, float]
    tip_px: Tuple[float, float]
    radius_px: float
    root_area_px: int
    tip_area_px: int


class AngleEstimator:
    """Bending angle from images; holds the last marker boxes for the next frame's search."""

    def __init__(self, params: Optional[EstimatorParameters] = None):
        self._params = params or EstimatorParameters()
        k = self._params.morph_kernel_px
        self._kernel = (cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k))
                        if k >= 2 else None)
        self._last_boxes = [None, None]  # blue (root), red (tip)

    @property
    def params(self) -> EstimatorParameters:
        return self._params

    def reset(self) -> None:
        """Forget the previous frame's marker positions."""
        self._last_boxes = [None, None]

    def estimate(self, image: np.ndarray, order: str = 'rgb') -> Estimate:
        """Angle of the actuator in `image` (HxWx3 uint8, channel order 'rgb' or 'bgr').

        Raises EstimationError (a ValueError) naming the reason when a marker
        is missing or too small, the image is not HxWx3 uint8, or the
        markers are implausibly far apart for the calibrated L0.
        """
        image = np.asarray(image)
        if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
            raise EstimationError(f'expected an HxWx3 uint8 image, got shape {image.shape} '
                                  f'dtype {image.dtype}')
        if image.shape[0] == 0 or image.shape[1] == 0:
            raise EstimationError(f'empty image {image.shape[1]}x{image.shape[0]}')
        if order not in ('rgb', 'bgr'):
            raise ValueError(f"order must be 'rgb' or 'bgr', got {order!r}")
        try:
            if self._params.method == 'paper':
                root, tip = self._find_paper(image, order)
            else:
                root, tip = self._find_hsv(image, order)
        except MarkerNotFoundError as exc:
            self.reset()
            raise EstimationError(str(exc)) from exc
        return self._angle(root, tip)

    def estimate_view(self, view: ColourView) -> Estimate:
        """`estimate` of an `image_conversion.image_view` result."""
        return self.estimate(view.pixels, view.order)

    def _angle(self, root: Blob, tip: Blob) -> Estimate:
        p = self._params
        along, lateral = geometry.chord_components(root.centre_px, tip.centre_px,
                                                   p.base_axis_rad)
        chord = math.hypot(along, lateral)
        if p.straight_length_px > 0 and chord > p.max_chord_ratio * p.straight_length_px:
            self.reset()
            raise EstimationError(
                f'markers {chord:.1f} px apart, more than max_chord_ratio * L0 = '
                f'{p.max_chord_ratio:g} * {p.straight_length_px:.1f} px: wrong blobs?')
        angle = float(geometry.bending_angle_rad(root.centre_px, tip.centre_px, p.base_axis_rad))
        radius = float(geometry.radius_of_curvature_px(root.centre_px, tip.centre_px,
                                                       p.base_axis_rad))
        return Estimate(angle, tuple(map(float, root.centre_px)), tuple(map(float, tip.centre_px)),
                        radius, root.area_px, tip.area_px)

    def _find_paper(self, image, order):
        grey = grey_image(image, order)
        threshold = self._params.paper_threshold
        return (paper_centroid(image, order, 'blue', threshold, grey),
                paper_centroid(image, order, 'red', threshold, grey))

    def _find_hsv(self, image, order):
        p = self._params
        ranges = (p.blue_range, p.red_range)
        names = ('blue root', 'red tip')
        blobs = [None, None]
        if p.track:
            for i in range(2):
                if self._last_boxes[i] is not None:
                    blobs[i] = self._refine(image, order, ranges[i], names[i],
                                            self._last_boxes[i], check_edges=True)
        missing = [i for i in range(2) if blobs[i] is None]
        if missing:
            step = p.coarse_step
            boxes = hsv_blobs_coarse(image, order, [ranges[i] for i in missing], step,
                                     p.min_blob_area_px) if step > 1 else [
                (0, 0, image.shape[1], image.shape[0])] * len(missing)
            for i, box in zip(missing, boxes):
                if box is None:
                    # Nothing in the coarse image: a full-resolution pass gives the reason.
                    box = (0, 0, image.shape[1], image.shape[0])
                blobs[i] = self._refine(image, order, ranges[i], names[i], box,
                                        check_edges=False, margin=step + p.window_margin_px)
        self._last_boxes = [b.bbox for b in blobs]
        return blobs[0], blobs[1]

    def _refine(self, image, order, hsv_range, name, box, check_edges, margin=None):
        """Blob in a full-resolution window around `box`; None if it runs off the window."""
        p = self._params
        margin = p.window_margin_px if margin is None else margin
        height, width = image.shape[:2]
        x, y, w, h = box
        x0, y0 = max(0, x - margin), max(0, y - margin)
        x1, y1 = min(width, x + w + margin), min(height, y + h + margin)
        try:
            blob = hsv_blob(image[y0:y1, x0:x1], order, hsv_range, name, p.min_blob_area_px,
                            self._kernel, p.intensity_weighted, offset=(x0, y0),
                            weight_floor=p.weight_floor)
        except MarkerNotFoundError:
            if check_edges:
                return None
            raise
        if check_edges:
            bx, by, bw, bh = blob.bbox
            touches = ((bx <= x0 and x0 > 0) or (by <= y0 and y0 > 0)
                       or (bx + bw >= x1 and x1 < width) or (by + bh >= y1 and y1 < height))
            if touches:
                return None  # the marker moved further than the margin: search again
        return blob
