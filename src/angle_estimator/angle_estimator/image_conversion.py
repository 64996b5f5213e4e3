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

"""sensor_msgs/Image fields -> numpy colour image, without rclpy and without copies.

The message carries `height`, `width`, `encoding`, `step` (bytes per row,
possibly more than width * channels: row padding), `is_bigendian` and the
raw `data`. Only 8-bit colour encodings are accepted (the markers are found
by colour; mono8 has none). For 8-bit channels the byte order does not
matter, but the flag must still be 0 or 1.

`image_view` returns a strided view of `data` in the message's own channel
order (no copy); `image_to_rgb` returns the same pixels as an RGB view.
"""

from typing import NamedTuple

import numpy as np

#: encoding -> (channels, index of R, G, B within a pixel)
ENCODINGS = {
    'rgb8': (3, (0, 1, 2)),
    'bgr8': (3, (2, 1, 0)),
    'rgba8': (4, (0, 1, 2)),
    'bgra8': (4, (2, 1, 0)),
}


class ImageFormatError(ValueError):
    """The image message cannot be read as an 8-bit colour image (reason in the text)."""


class ColourView(NamedTuple):
    """HxWx3 uint8 view of the message data and the order of its channels."""

    pixels: np.ndarray
    order: str  # 'rgb' or 'bgr'


def image_view(height, width, encoding, step, is_bigendian, data) -> ColourView:
    """Zero-copy HxWx3 view of an image message's data in its own order ('rgb'/'bgr').

    Raises ImageFormatError naming the problem: unsupported encoding, empty
    image, step smaller than width * channels, data length != height * step,
    or an is_bigendian flag other than 0/1.
    """
    if encoding not in ENCODINGS:
        hint = ' (mono images have no colour to find the markers by)' \
            if str(encoding).startswith('mono') else ''
        raise ImageFormatError(
            f'unsupported encoding {encoding!r}{hint}; accepted: {", ".join(ENCODINGS)}')
    if not isinstance(is_bigendian, (bool, int, np.integer)) or int(is_bigendian) not in (0, 1):
        raise ImageFormatError(f'is_bigendian must be 0 or 1, got {is_bigendian!r}')
    height, width, step = int(height), int(width), int(step)
    if height <= 0 or width <= 0:
        raise ImageFormatError(f'empty image: {width}x{height} pixels')
    channels, _ = ENCODINGS[encoding]
    if step < width * channels:
        raise ImageFormatError(
            f'step {step} B is smaller than width * channels = {width} * {channels} '
            f'= {width * channels} B for {encoding}')
    buffer = np.frombuffer(data, dtype=np.uint8)
    if buffer.size != height * step:
        raise ImageFormatError(
            f'data length {buffer.size} B does not match height * step = '
            f'{height} * {step} = {height * step} B')
    # Rows `step` bytes apart, pixels `channels` bytes apart: a view, no copy.
    pixels = np.lib.stride_tricks.as_strided(
        buffer, shape=(height, width, channels), strides=(step, channels, 1),
        writeable=False)
    if channels == 4:
        pixels = pixels[:, :, :3]
    return ColourView(pixels, 'rgb' if encoding.startswith('rgb') else 'bgr')


def image_to_rgb(height, width, encoding, step, is_bigendian, data) -> np.ndarray:
    """HxWx3 uint8 RGB view of an image message's data (no copy; read-only).

    Honours `step` (row padding) and the channel order of `encoding`
    (rgb8, bgr8, rgba8, bgra8; alpha dropped). Errors as `image_view`.
    """
    view = image_view(height, width, encoding, step, is_bigendian, data)
    return view.pixels if view.order == 'rgb' else view.pixels[:, :, ::-1]


def cdr_view(image) -> ColourView:
    """`message_view` of an `actuator_ros_utils.image_cdr.CdrImage`, reusing its pixel view.

    decode_image has checked the lengths and the step and made the strided
    view already; building a second one from `data` would cost as much again
    (docs/latency.md, "Per-frame work written for cold caches"). The checks
    that are the estimator's own (accepted encodings, the flag, an empty
    image) are the same as `image_view`'s, with the same errors.
    """
    encoding, pixels = image.encoding, image.pixels
    if pixels is None or encoding not in ENCODINGS or image.is_bigendian not in (0, 1) \
            or image.height <= 0 or image.width <= 0:
        return message_view(image)   # raises the error that names the problem
    if pixels.shape[2] == 4:
        pixels = pixels[:, :, :3]
    return ColourView(pixels, 'rgb' if encoding.startswith('rgb') else 'bgr')


def message_view(msg) -> ColourView:
    """`image_view` of a sensor_msgs/Image-like object (rclpy or rosbags message)."""
    return image_view(msg.height, msg.width, msg.encoding, msg.step, msg.is_bigendian, msg.data)
