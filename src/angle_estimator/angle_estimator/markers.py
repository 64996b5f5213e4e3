"""Finding the red tip and blue root markers in a colour image (pure OpenCV/numpy).

Two methods:
- `paper_centroid`: the six steps of the paper's §3.1 as printed: grey image,
  channel split, the pixels whose colour channel stands out from the grey
  level by a threshold, the centroid of all of them.
- `hsv_blob` / `hsv_blobs_coarse`: HSV thresholds, morphological clean-up,
  the largest connected blob, and its sub-pixel centroid (image moments,
  optionally weighted by the colour's excess over the other channels, which
  is linear in how much marker a blurred rim pixel holds).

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


def largest_blob(mask: np.ndarray):
    """(label image, index, stats) of the largest 8-connected blob of `mask`, or None."""
    count, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    if count <= 1:
        return None
    index = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    return labels, index, stats[index]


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


def hsv_blob(window: np.ndarray, order: str, hsv_range: HsvRange, name: str,
             min_area_px: int, kernel: Optional[np.ndarray], weighted: bool,
             offset=(0, 0), weight_floor: int = 40) -> Blob:
    """The largest blob of `hsv_range` in `window` with its sub-pixel centre.

    `name` starts with the marker colour ('red ...' or 'blue ...'). With
    `weighted`, the centre is the centroid of the colour excess minus
    `weight_floor` (`colour_excess`) over the blob grown by 2 px, so the
    blurred rim counts in proportion to how much marker it holds; otherwise
    the centroid of the blob's pixels. `offset` (x, y) of the window in the
    full image is added. Raises MarkerNotFoundError when there is no blob of
    at least `min_area_px`.
    """
    window = np.ascontiguousarray(window)
    hsv = to_hsv(window, order)
    mask = hsv_range.mask(hsv)
    if kernel is not None:
        # Opening removes noise specks; closing fills pinholes inside the marker.
        mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, kernel)
        mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, kernel)
    found = largest_blob(mask)
    if found is None:
        raise MarkerNotFoundError(f'{name} marker not found (no pixel in its HSV range)')
    labels, index, stat = found
    area = int(stat[cv2.CC_STAT_AREA])
    if area < min_area_px:
        raise MarkerNotFoundError(
            f'{name} marker too small: largest blob {area} px < min_blob_area_px {min_area_px}')
    x, y, w, h = (int(v) for v in stat[:4])
    if weighted:
        # The rim outside the threshold still holds part of the marker: grow the blob.
        grow = 2
        x0, y0 = max(x - grow, 0), max(y - grow, 0)
        x1, y1 = min(x + w + grow, window.shape[1]), min(y + h + grow, window.shape[0])
        inside = (labels[y0:y1, x0:x1] == index).astype(np.uint8)
        region = cv2.dilate(inside, _GROW_KERNEL, iterations=grow)
        excess = colour_excess(window[y0:y1, x0:x1], order, name.split()[0])
        weights = cv2.subtract(excess, weight_floor)
        weights = cv2.multiply(weights, region)
        m = cv2.moments(weights)
        if m['m00'] == 0:
            raise MarkerNotFoundError(f'{name} marker has no colour above weight_floor '
                                      f'{weight_floor}')
    else:
        x0, y0 = x, y
        m = cv2.moments((labels[y:y + h, x:x + w] == index).astype(np.uint8), binaryImage=True)
    cx = x0 + m['m10'] / m['m00']
    cy = y0 + m['m01'] / m['m00']
    return Blob((offset[0] + cx, offset[1] + cy), area, (offset[0] + x, offset[1] + y, w, h))


def hsv_blobs_coarse(image: np.ndarray, order: str, ranges, step: int, min_area_px: int):
    """Rough bounding boxes (x, y, w, h) [full-resolution px] of the largest blob per range.

    Works on the image decimated by `step` (every step-th pixel of every
    step-th row), so it costs about 1/step^2 of a full pass. Returns a list
    with a box or None per range.
    """
    small = np.ascontiguousarray(image[::step, ::step])
    hsv = to_hsv(small, order)
    boxes = []
    for hsv_range in ranges:
        found = largest_blob(hsv_range.mask(hsv))
        if found is None or found[2][cv2.CC_STAT_AREA] * step * step < min_area_px:
            boxes.append(None)
            continue
        x, y, w, h = (int(v) for v in found[2][:4])
        boxes.append((x * step, y * step, w * step, h * step))
    return boxes


def paper_centroid(image: np.ndarray, order: str, name: str, threshold: int,
                   grey: Optional[np.ndarray] = None) -> Blob:
    """Centroid of all pixels whose `name` ('red'/'blue') channel exceeds grey by > threshold.

    The paper's steps 1-5 (§3.1): grey image, channel split, the pixels of
    that colour "in comparison with a gray scale", their centre. No blob
    selection: every such pixel counts, stray ones included.
    """
    image = np.ascontiguousarray(image)
    if grey is None:
        grey = cv2.cvtColor(image, _TO_GREY[order])
    channel = image[:, :, _CHANNEL[order][name]]
    # Saturating uint8 difference: channel - grey, 0 where the channel is darker.
    excess = cv2.subtract(channel, grey)
    _, mask = cv2.threshold(excess, threshold, 255, cv2.THRESH_BINARY)
    m = cv2.moments(mask, binaryImage=True)
    if m['m00'] == 0:
        raise MarkerNotFoundError(
            f'{name} marker not found: no pixel with {name} - grey > {threshold}')
    area = int(round(m['m00']))
    return Blob((m['m10'] / m['m00'], m['m01'] / m['m00']), area, (0, 0, 0, 0))


def grey_image(image: np.ndarray, order: str) -> np.ndarray:
    """Step 1 of the paper: the grey-scale image (OpenCV's luma weights)."""
    return cv2.cvtColor(np.ascontiguousarray(image), _TO_GREY[order])
