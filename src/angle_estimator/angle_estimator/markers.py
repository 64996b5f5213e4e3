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

"""Finding the red tip and blue root markers in a colour image (pure OpenCV/numpy).

Two methods:
- `paper_centroid`: the six steps of the paper's §3.1 as printed: grey image,
  channel split, the pixels whose colour channel stands out from the grey
  level by a threshold, the centroid of all of them.
  `paper_mask` + `components` give the same pixels grouped into blobs.
- `hsv_components` / `hsv_blobs_coarse`: HSV thresholds, morphological
  clean-up, every connected blob (the geometry gate picks the marker), and
  `weighted_centre`: the sub-pixel centroid (image moments, optionally
  weighted by the colour's excess over the other channels, which is linear
  in how much marker a blurred rim pixel holds).

Images are HxWx3 uint8 in the order given ('rgb' or 'bgr'); positions are
(x, y) pixel coordinates of pixel centres (x right, y down).
"""

from typing import NamedTuple, Optional, Tuple

import cv2
import numpy as np

_TO_HSV = {'rgb': cv2.COLOR_RGB2HSV, 'bgr': cv2.COLOR_BGR2HSV}
_TO_GREY = {'rgb': cv2.COLOR_RGB2GRAY, 'bgr': cv2.COLOR_BGR2GRAY}
#: index of the red and blue channel for each order
_CHANNEL = {'rgb': {'red': 0, 'blue': 2}, 'bgr': {'red': 2, 'blue': 0}}
_GROW_KERNEL = np.ones((3, 3), np.uint8)


class MarkerNotFoundError(ValueError):
    """A marker is missing or too small in the image (reason in the text)."""


class HsvRange(NamedTuple):
    """OpenCV HSV range of a marker: hue 0..179 (wraps when hue_min > hue_max), S, V 0..255."""

    hue_min: int
    hue_max: int
    sat_min: int
    val_min: int

    def mask(self, hsv: np.ndarray) -> np.ndarray:
        """uint8 mask (255 inside) of the pixels of `hsv` in this range."""
        if self.hue_min <= self.hue_max:
            return cv2.inRange(hsv, (self.hue_min, self.sat_min, self.val_min),
                               (self.hue_max, 255, 255))
        # Red sits across hue 0 = 180 in OpenCV: two ranges joined.
        low = cv2.inRange(hsv, (0, self.sat_min, self.val_min), (self.hue_max, 255, 255))
        high = cv2.inRange(hsv, (self.hue_min, self.sat_min, self.val_min), (179, 255, 255))
        return cv2.bitwise_or(low, high)


class Blob(NamedTuple):
    """A marker found in the image: centre (x, y) [px], area [px], bounding box (x, y, w, h)."""

    centre_px: Tuple[float, float]
    area_px: int
    bbox: Tuple[int, int, int, int]


def to_hsv(image: np.ndarray, order: str) -> np.ndarray:
    """HSV image (OpenCV ranges) of a contiguous-or-not HxWx3 uint8 image."""
    return cv2.cvtColor(np.ascontiguousarray(image), _TO_HSV[order])


def colour_excess(image: np.ndarray, order: str, colour: str) -> np.ndarray:
    """uint8 excess of the `colour` channel over the larger of the other two, 0 if below.

    For red R - max(G, B), for blue B - max(R, G). Linear in the mixing
    fraction of a marker pixel with its surroundings (blur, anti-aliasing),
    and proportional to the light, so it is a fair weight for a centroid.
    """
    channels = cv2.split(np.ascontiguousarray(image))
    index = _CHANNEL[order][colour]
    others = [channels[i] for i in range(3) if i != index]
    return cv2.subtract(channels[index], cv2.max(others[0], others[1]))


class Component(NamedTuple):
    """A blob and where to find its pixels again: the label image of its window."""

    blob: Blob
    labels: np.ndarray   # label image of the window the blob was found in
    label: int           # the blob's label in it
    window: np.ndarray   # the window's pixels (for the weighted centre)
    offset: Tuple[int, int]  # (x, y) of the window in the full image


def components(mask: np.ndarray, min_area_px: int, offset=(0, 0), step: int = 1):
    """(labels, [(Blob, label), ...]) of the 8-connected blobs of `mask` of >= min_area_px.

    Blob centres are the plain centroids of the blob's pixels; `step` is the
    decimation of `mask` (areas, boxes and centres are given in full
    resolution pixels), `offset` (x, y) the position of the mask in the image.
    """
    count, labels, stats, centroids = cv2.connectedComponentsWithStats(mask, connectivity=8)
    if count <= 1:
        return labels, []
    areas = stats[1:, cv2.CC_STAT_AREA] * (step * step)
    keep = np.nonzero(areas >= min_area_px)[0] + 1
    ox, oy = offset
    found = []
    for i in keep.tolist():
        x, y, w, h = (int(v) for v in stats[i, :4])
        cx, cy = centroids[i]
        found.append((Blob((ox + float(cx) * step, oy + float(cy) * step),
                           int(stats[i, cv2.CC_STAT_AREA]) * step * step,
                           (ox + x * step, oy + y * step, w * step, h * step)), i))
    return labels, found


def hsv_mask(window: np.ndarray, order: str, hsv_range: HsvRange,
             kernel: Optional[np.ndarray]) -> np.ndarray:
    """uint8 mask of `window`'s pixels in `hsv_range`, cleaned by opening and closing."""
    mask = hsv_range.mask(to_hsv(window, order))
    if kernel is not None:
        # Opening removes noise specks; closing fills pinholes inside the marker.
        mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, kernel)
        mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, kernel)
    return mask


def hsv_components(window: np.ndarray, order: str, hsv_range: HsvRange, min_area_px: int,
                   kernel: Optional[np.ndarray], offset=(0, 0)):
    """Every blob of `hsv_range` in the full-resolution `window` as a list of Component."""
    window = np.ascontiguousarray(window)
    labels, found = components(hsv_mask(window, order, hsv_range, kernel), min_area_px, offset)
    return [Component(blob, labels, label, window, offset) for blob, label in found]


def weighted_centre(component: Component, order: str, colour: str, weighted: bool,
                    weight_floor: int = 40) -> Tuple[float, float]:
    """Sub-pixel centre (x, y) [px, full image] of a Component.

    With `weighted`, the centroid of the colour excess minus `weight_floor`
    (`colour_excess`) over the blob grown by 2 px, so the blurred rim counts
    in proportion to how much marker it holds; otherwise the centroid of the
    blob's pixels. Raises MarkerNotFoundError when no pixel has weight.
    """
    blob, labels, index, window, (ox, oy) = component
    x, y, w, h = blob.bbox
    x, y = x - ox, y - oy
    if not weighted:
        return blob.centre_px
    # The rim outside the threshold still holds part of the marker: grow the blob.
    grow = 2
    x0, y0 = max(x - grow, 0), max(y - grow, 0)
    x1, y1 = min(x + w + grow, window.shape[1]), min(y + h + grow, window.shape[0])
    # 255 inside the blob (one OpenCV call: fewer calls per frame, docs/latency.md), grown.
    inside = cv2.compare(labels[y0:y1, x0:x1], index, cv2.CMP_EQ)
    region = cv2.dilate(inside, _GROW_KERNEL, iterations=grow)
    excess = colour_excess(window[y0:y1, x0:x1], order, colour)
    # region is 0 or 255 (every bit set): AND keeps the weight inside, 0 outside.
    weights = cv2.bitwise_and(cv2.subtract(excess, weight_floor), region)
    m = cv2.moments(weights)
    if m['m00'] == 0:
        raise MarkerNotFoundError(f'{colour} marker has no colour above weight_floor '
                                  f'{weight_floor}')
    return (ox + x0 + m['m10'] / m['m00'], oy + y0 + m['m01'] / m['m00'])


def decimate(image: np.ndarray, step: int) -> np.ndarray:
    """Every step-th pixel of every step-th row: image[::step, ::step] (the last may be cut).

    OpenCV's nearest-neighbour resize with scale 1/step samples source pixel
    floor(i * step), the same pixels, about 4x faster than numpy's strided
    copy of a 3-channel view; it drops the last sample when the size is not
    a multiple of step (round instead of ceil).
    """
    if step == 1:
        return np.ascontiguousarray(image)
    return cv2.resize(image, (0, 0), fx=1.0 / step, fy=1.0 / step,
                      interpolation=cv2.INTER_NEAREST)


def hsv_blobs_coarse(image: np.ndarray, order: str, ranges, step: int, min_area_px: int,
                     offset=(0, 0)):
    """Rough blobs [full-resolution px] per range, found in the image decimated by `step`.

    Works on every step-th pixel of every step-th row, so it costs about
    1/step^2 of a full pass. Returns, per range, the list of Blob (plain
    centroids, areas and boxes scaled back) whose area is >= min_area_px.
    """
    hsv = to_hsv(decimate(image, step), order)
    return [[blob for blob, _ in components(hsv_range.mask(hsv), min_area_px, offset, step)[1]]
            for hsv_range in ranges]


def paper_mask(image: np.ndarray, order: str, name: str, threshold: int,
               grey: np.ndarray, channels=None) -> np.ndarray:
    """Mask the pixels whose `name` channel exceeds grey by > threshold (steps 2-3 of §3.1).

    `channels` may hold `cv2.split(image)` already (step 2, done once for both colours).
    """
    if channels is None:
        channels = cv2.split(np.ascontiguousarray(image))
    channel = channels[_CHANNEL[order][name]]
    # Saturating uint8 difference: channel - grey, 0 where the channel is darker.
    excess = cv2.subtract(channel, grey)
    _, mask = cv2.threshold(excess, threshold, 255, cv2.THRESH_BINARY)
    return mask


def mask_centroid(mask: np.ndarray, offset=(0, 0)):
    """(x, y) [px] centroid and pixel count of a binary mask (step 4 of §3.1), or None."""
    m = cv2.moments(mask, binaryImage=True)
    if m['m00'] == 0:
        return None
    return (offset[0] + m['m10'] / m['m00'], offset[1] + m['m01'] / m['m00']), int(round(m['m00']))


def paper_centroid(image: np.ndarray, order: str, name: str, threshold: int,
                   grey: Optional[np.ndarray] = None) -> Blob:
    """Centroid of all pixels whose `name` ('red'/'blue') channel exceeds grey by > threshold.

    The paper's steps 1-5 (§3.1): grey image, channel split, the pixels of
    that colour "in comparison with a gray scale", their centre. No blob
    selection: every such pixel counts, stray ones included.
    """
    image = np.ascontiguousarray(image)
    if grey is None:
        grey = grey_image(image, order)
    found = mask_centroid(paper_mask(image, order, name, threshold, grey))
    if found is None:
        raise MarkerNotFoundError(
            f'{name} marker not found: no pixel with {name} - grey > {threshold}')
    centre, area = found
    return Blob(centre, area, (0, 0, 0, 0))


def grey_image(image: np.ndarray, order: str) -> np.ndarray:
    """Step 1 of the paper: the grey-scale image (OpenCV's luma weights)."""
    return cv2.cvtColor(np.ascontiguousarray(image), _TO_GREY[order])
