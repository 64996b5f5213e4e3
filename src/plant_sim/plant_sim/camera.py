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

"""Synthetic camera images of the bending actuator with a red tip and a blue root marker.

Geometry (shared with angle_estimator): image x right, y down, pixels. The
straight actuator leaves base_px along a = (cos beta, sin beta), beta =
base_axis_rad (default -pi/2: up in the image); the lateral direction is
b = (-sin beta, cos beta) (default (1, 0): a positive angle bends to the
right). The body is a constant-curvature arc of length L = length_m *
scale_px_per_m [px], curvature kappa = theta / L; the point at arc length s is

    base + a sin(kappa s)/kappa + b (1 - cos(kappa s))/kappa,

computed as s*sinc and s*(x/2)*sinc^2 forms so theta = 0 is the straight line.
The blue root marker is centred on the base point, the red tip marker on the
arc end; the chord root -> tip makes theta/2 with a (paper eq. 23).

Rendering: the background (with the illumination gradient, and an object to
grip if there is one: a green disc, far in hue from both markers and with no
red or blue excess over grey) is precomputed.
Per frame only a region of interest around the actuator is drawn (OpenCV
anti-aliased polyline and circles with 1/16 px sub-pixel precision), blurred
and lit; then optional noise and frame drops are applied. Colours are given
as RGB; with encoding 'bgr8' the image channels are in BGR order.

Noise: additive Gaussian of noise_std (grey levels), saturating. For speed
the per-frame field is a window at a random offset into one seeded Gaussian
sequence of twice the frame size (regenerated on reset()), so frames differ
but are not statistically independent of each other: good for robustness
tests of an estimator, not for noise statistics across frames.

Dropped frames: with probability drop_probability a frame is dropped:
Frame.dropped is True and Frame.image is None (the node then publishes
nothing for that tick); tip_px/root_px still hold the truth.
"""

import math
import numbers
from dataclasses import dataclass, replace
from typing import NamedTuple, Optional, Tuple

import cv2
import numpy as np

from actuator_ros_utils.param_spec import is_finite_real

#: Straight actuator of Table 1 (n l = 7.26 mm) about 250 px long.
DEFAULT_SCALE_PX_PER_M = 250.0 / 7.26e-3
_SHIFT = 4  # OpenCV sub-pixel bits: coordinates in 1/16 px
_ONE = 1 << _SHIFT
_NOTHING = ()  # a frame that drew nothing (the actuator entirely outside the image)


@dataclass(frozen=True)
class CameraParameters:
    """Synthetic camera: resolution, pose of the actuator in the image, looks, defects.

    base_px: root (base) point (x, y) [px]; base_axis_rad: direction of the
    straight actuator in the image [rad]; body_width_px: drawn body thickness
    (thinner than the real 1.85 mm so the tip and root markers stay apart at
    large bends); marker_radius_px: radius of the red and blue discs.
    noise_std: Gaussian sensor noise [grey levels]; blur_sigma_px: Gaussian
    blur sigma [px] (0: none); illumination_gradient: relative brightness
    change across the image along illumination_angle_rad (0.4: from 0.8 to
    1.2 of the nominal); drop_probability: chance a frame is dropped.
    """

    width_px: int = 640
    height_px: int = 480
    scale_px_per_m: float = DEFAULT_SCALE_PX_PER_M
    base_px: Tuple[float, float] = (320.0, 370.0)
    base_axis_rad: float = -math.pi / 2
    body_width_px: float = 8.0
    marker_radius_px: float = 6.0
    body_rgb: Tuple[int, int, int] = (205, 195, 170)
    background_rgb: Tuple[int, int, int] = (80, 85, 90)
    tip_rgb: Tuple[int, int, int] = (220, 30, 30)
    root_rgb: Tuple[int, int, int] = (30, 60, 220)
    object_rgb: Tuple[int, int, int] = (70, 160, 80)
    noise_std: float = 0.0
    blur_sigma_px: float = 0.0
    illumination_gradient: float = 0.0
    illumination_angle_rad: float = 0.0
    drop_probability: float = 0.0
    encoding: str = 'rgb8'
    seed: int = 0
    arc_points: int = 48

    def __post_init__(self):
        def need(ok, message, value):
            if not ok:
                raise ValueError(f'{message}, got {value!r}')
        for name in ('width_px', 'height_px', 'seed', 'arc_points'):
            value = getattr(self, name)
            need(isinstance(value, numbers.Integral) and not isinstance(value, bool),
                 f'{name} must be an integer', value)
        need(16 <= self.width_px <= 8192, 'width_px must be in [16, 8192]', self.width_px)
        need(16 <= self.height_px <= 8192, 'height_px must be in [16, 8192]', self.height_px)
        need(self.seed >= 0, 'seed must be >= 0 (numpy seeds are non-negative)', self.seed)
        need(self.arc_points >= 2, 'arc_points must be >= 2', self.arc_points)
        for name in ('scale_px_per_m', 'base_axis_rad', 'body_width_px', 'marker_radius_px',
                     'noise_std', 'blur_sigma_px', 'illumination_gradient',
                     'illumination_angle_rad', 'drop_probability'):
            value = getattr(self, name)
            need(is_finite_real(value), f'{name} must be a finite number', value)
        need(self.scale_px_per_m > 0, 'scale_px_per_m must be > 0', self.scale_px_per_m)
        need(self.body_width_px >= 1, 'body_width_px must be >= 1', self.body_width_px)
        need(self.marker_radius_px >= 1, 'marker_radius_px must be >= 1',
             self.marker_radius_px)
        need(self.noise_std >= 0, 'noise_std must be >= 0', self.noise_std)
        need(self.blur_sigma_px >= 0, 'blur_sigma_px must be >= 0', self.blur_sigma_px)
        need(0 <= self.illumination_gradient < 2,
             'illumination_gradient must be in [0, 2)', self.illumination_gradient)
        need(0 <= self.drop_probability <= 1, 'drop_probability must be in [0, 1]',
             self.drop_probability)
        need(self.encoding in ('rgb8', 'bgr8'), "encoding must be 'rgb8' or 'bgr8'",
             self.encoding)
        need(len(self.base_px) == 2 and all(
            is_finite_real(v) for v in self.base_px),
             'base_px must be two finite numbers (x, y)', self.base_px)
        for name in ('body_rgb', 'background_rgb', 'tip_rgb', 'root_rgb', 'object_rgb'):
            value = getattr(self, name)
            need(len(value) == 3 and all(0 <= int(c) <= 255 for c in value),
                 f'{name} must be three integers in [0, 255]', value)

    def replace(self, **changes) -> 'CameraParameters':
        return replace(self, **changes)


class Frame(NamedTuple):
    """A rendered image (H x W x 3 uint8, or None if dropped) and the true marker centres."""

    image: Optional[np.ndarray]
    tip_px: Tuple[float, float]
    root_px: Tuple[float, float]
    dropped: bool


def arc_xy_px(angle_rad: float, length_px: float, base_px, base_axis_rad: float,
              count: int = 48):
    """`arc_points_px` as two lists (xs, ys) [px], in scalar arithmetic.

    The renderer calls this once per frame: on a machine whose caches are
    cold at every frame a dozen small numpy calls cost more than 48 rounds of
    `math` (the figures: docs/latency.md, "Per-frame work written for cold caches").
    """
    ca, sa = math.cos(base_axis_rad), math.sin(base_axis_rad)
    bx, by = float(base_px[0]), float(base_px[1])
    step = length_px / (count - 1)
    xs, ys = [], []
    if abs(angle_rad) < 1e-6:   # straight: p(s) = base + a s (+ b s x / 2 to first order)
        for k in range(count):
            s = k * step
            lateral = s * (angle_rad * s / length_px) / 2.0
            xs.append(bx + s * ca - lateral * sa)
            ys.append(by + s * sa + lateral * ca)
        return xs, ys
    radius = length_px / angle_rad   # 1 / kappa
    for k in range(count):
        x = angle_rad * (k * step) / length_px
        half = math.sin(0.5 * x)
        along, lateral = radius * math.sin(x), 2.0 * radius * half * half  # 1 - cos x
        xs.append(bx + along * ca - lateral * sa)
        ys.append(by + along * sa + lateral * ca)
    return xs, ys


def arc_points_px(angle_rad: float, length_px: float, base_px, base_axis_rad: float,
                  count: int = 48) -> np.ndarray:
    """(count, 2) points [px] of the constant-curvature arc, from the base to the tip.

    p(s) = base + a sin(kappa s)/kappa + b (1 - cos(kappa s))/kappa with
    kappa = theta / L, a = (cos beta, sin beta), b = (-sin beta, cos beta);
    near theta = 0 (|theta| < 1e-6 rad) the first-order terms a s + b s x / 2
    with x = kappa s (their error is below 1e-12 L there).
    """
    xs, ys = arc_xy_px(angle_rad, length_px, base_px, base_axis_rad, count)
    return np.column_stack((xs, ys))


def tip_px(angle_rad: float, length_px: float, base_px, base_axis_rad: float):
    """Arc end point (x, y) [px]: the centre of the red tip marker."""
    xs, ys = arc_xy_px(angle_rad, length_px, base_px, base_axis_rad, count=2)
    return xs[-1], ys[-1]


def object_disc_px(grip_object, camera_params: CameraParameters):
    """((x, y), radius) [px] of an object disc (actuator frame [m], actuator_model.grip)."""
    cp = camera_params
    ca, sa = math.cos(cp.base_axis_rad), math.sin(cp.base_axis_rad)
    along = grip_object.centre_along_m * cp.scale_px_per_m
    lateral = grip_object.centre_lateral_m * cp.scale_px_per_m
    return ((cp.base_px[0] + along * ca - lateral * sa, cp.base_px[1] + along * sa + lateral * ca),
            grip_object.radius_m * cp.scale_px_per_m)


class CameraRenderer:
    """Renders frames of an actuator of straight length length_m [m].

    grip_object: an object disc (actuator_model.grip.DiscObject) drawn behind
    the body in object_rgb, or None.
    """

    def __init__(self, camera_params: CameraParameters, length_m: float, grip_object=None):
        if not (math.isfinite(length_m) and length_m > 0):
            raise ValueError(f'length_m must be > 0, got {length_m!r}')
        self.grip_object = grip_object
        self._params = cp = camera_params
        self._length_px = length_m * cp.scale_px_per_m
        order = (lambda c: tuple(int(v) for v in c)) if cp.encoding == 'rgb8' else (
            lambda c: tuple(int(v) for v in c[::-1]))
        self._body, self._tip, self._root = order(cp.body_rgb), order(cp.tip_rgb), \
            order(cp.root_rgb)
        self._bg_colour = np.array(order(cp.background_rgb), dtype=np.uint8)
        h, w = cp.height_px, cp.width_px
        self._gain = None
        if cp.illumination_gradient > 0:
            ys, xs = np.mgrid[0:h, 0:w].astype(np.float32)
            u = ((xs - (w - 1) / 2) * math.cos(cp.illumination_angle_rad)
                 + (ys - (h - 1) / 2) * math.sin(cp.illumination_angle_rad))
            extent = float(np.abs(u).max()) or 1.0
            gain = 1.0 + cp.illumination_gradient * 0.5 * u / extent
            self._gain = np.repeat(gain[:, :, None], 3, axis=2).astype(np.float32)
        # Unlit background: the canvas of each region of interest (a slice copy is ~50x
        # faster than numpy's broadcast fill of a colour).
        self._plain = np.empty((h, w, 3), dtype=np.uint8)
        self._plain[:] = self._bg_colour
        if grip_object is not None:
            (cx, cy), radius = object_disc_px(grip_object, cp)
            # clipped far outside the image: OpenCV's fixed point takes int32 coordinates
            limit = 4 * max(w, h)
            cx, cy = min(max(cx, -limit), limit), min(max(cy, -limit), limit)
            cv2.circle(self._plain, (int(round(cx * _ONE)), int(round(cy * _ONE))),
                       int(round(min(radius, limit) * _ONE)), order(cp.object_rgb),
                       thickness=-1, lineType=cv2.LINE_AA, shift=_SHIFT)
        self._background = self._light(self._plain, (0, h, 0, w))
        self._margin = int(math.ceil(max(cp.body_width_px / 2, cp.marker_radius_px)
                                     + 3 * cp.blur_sigma_px + 3))
        self._last_out = self._last = None
        self.reset()

    @property
    def params(self) -> CameraParameters:
        return self._params

    @property
    def length_px(self) -> float:
        return self._length_px

    def reset(self) -> None:
        """Re-seed the noise and drop generator (same seed, same sequence of frames)."""
        cp = self._params
        self._rng = np.random.default_rng(cp.seed)
        self._noise = None
        if cp.noise_std > 0:
            size = cp.height_px * cp.width_px * 3
            field = np.rint(self._rng.standard_normal(2 * size) * cp.noise_std)
            field = np.clip(field, -255, 255)
            self._noise_pos = np.maximum(field, 0).astype(np.uint8)
            self._noise_neg = np.maximum(-field, 0).astype(np.uint8)
            self._noise = size

    def _light(self, image, box):
        if self._gain is None:
            return image
        y0, y1, x0, x1 = box
        lit = image.astype(np.float32)
        cv2.multiply(lit, self._gain[y0:y1, x0:x1], dst=lit)
        return np.clip(lit, 0, 255, out=lit).astype(np.uint8)

    def render(self, angle_rad: float) -> Frame:
        """Render the actuator bent to angle_rad [rad] (must be finite) into a new array."""
        cp = self._params
        return self._draw(angle_rad, np.empty((cp.height_px, cp.width_px, 3), np.uint8), None)

    def render_into(self, angle_rad: float, out: np.ndarray) -> Frame:
        """Draw the frame of angle_rad [rad] into the caller's (height, width, 3) uint8 `out`.

        The same pixels as render() (and the same noise and drop sequence),
        written into a buffer the caller reuses, e.g. the pixel view of an
        outgoing serialized message (rows may be padded: any row stride).
        Without noise only the regions that change are written: what the
        previous frame drew into the same `out` is restored from the
        background, so `out` must hold what the last render_into left there
        (pass a new array, or call forget_buffer(), after writing into it
        yourself). Frame.image is `out`; a dropped frame leaves it untouched.
        """
        cp = self._params
        if out.shape != (cp.height_px, cp.width_px, 3) or out.dtype != np.uint8:
            raise ValueError(f'out must be a ({cp.height_px}, {cp.width_px}, 3) uint8 array, '
                             f'got {out.shape} {out.dtype}')
        return self._draw(angle_rad, out, self._last if out is self._last_out else None)

    def forget_buffer(self) -> None:
        """Make the next render_into write its whole buffer (it was changed by someone else)."""
        self._last_out = self._last = None

    def _draw(self, angle_rad, out, last_box):
        if not math.isfinite(angle_rad):
            raise ValueError(f'angle_rad must be finite, got {angle_rad!r}')
        cp = self._params
        xs, ys = arc_xy_px(angle_rad, self._length_px, cp.base_px, cp.base_axis_rad,
                           cp.arc_points)
        tip = (xs[-1], ys[-1])
        root = (float(cp.base_px[0]), float(cp.base_px[1]))
        if cp.drop_probability > 0 and self._rng.random() < cp.drop_probability:
            return Frame(None, tip, root, True)
        h, w = cp.height_px, cp.width_px
        m = self._margin
        x0 = max(int(math.floor(min(xs))) - m, 0)
        x1 = min(int(math.ceil(max(xs))) + m + 1, w)
        y0 = max(int(math.floor(min(ys))) - m, 0)
        y1 = min(int(math.ceil(max(ys))) + m + 1, h)
        box = (y0, y1, x0, x1) if x1 > x0 and y1 > y0 else None
        noise = None
        if self._noise is not None:
            size = self._noise
            offset = int(self._rng.integers(0, size))
            shape = out.shape
            noise = (self._noise_pos[offset:offset + size].reshape(shape),
                     self._noise_neg[offset:offset + size].reshape(shape))
        if noise is not None:
            # Noise changes every pixel: background + noise is written in one pass (no copy).
            cv2.add(self._background, noise[0], dst=out)
            cv2.subtract(out, noise[1], dst=out)
        elif last_box is None:
            np.copyto(out, self._background)
        elif last_box is not _NOTHING:
            # Only the previous drawing differs from the background.
            ly0, ly1, lx0, lx1 = last_box
            out[ly0:ly1, lx0:lx1] = self._background[ly0:ly1, lx0:lx1]
        if box is not None:
            roi = self._light(self._draw_roi((xs, ys), tip, root, box), box)
            if noise is not None:
                cv2.add(roi, noise[0][y0:y1, x0:x1], dst=roi)
                cv2.subtract(roi, noise[1][y0:y1, x0:x1], dst=roi)
            out[y0:y1, x0:x1] = roi
        # With noise the next frame rewrites everything anyway.
        self._last_out, self._last = out, (box if box is not None else _NOTHING)
        return Frame(out, tip, root, False)

    def _draw_roi(self, points, tip, root, box):
        cp = self._params
        y0, y1, x0, x1 = box
        roi = self._plain[y0:y1, x0:x1].copy()
        xs, ys = points
        fixed = np.array([(round((x - x0) * _ONE), round((y - y0) * _ONE))
                          for x, y in zip(xs, ys)], dtype=np.int32)
        cv2.polylines(roi, [fixed.reshape(-1, 1, 2)], False, self._body,
                      thickness=max(int(round(cp.body_width_px)), 1),
                      lineType=cv2.LINE_AA, shift=_SHIFT)
        radius = int(round(cp.marker_radius_px * _ONE))
        for centre, colour in ((root, self._root), (tip, self._tip)):
            c = (int(round((centre[0] - x0) * _ONE)), int(round((centre[1] - y0) * _ONE)))
            cv2.circle(roi, c, radius, colour, thickness=-1, lineType=cv2.LINE_AA,
                       shift=_SHIFT)
        if cp.blur_sigma_px > 0:
            cv2.GaussianBlur(roi, (0, 0), cp.blur_sigma_px, dst=roi,
                             borderType=cv2.BORDER_REPLICATE)
        return roi
