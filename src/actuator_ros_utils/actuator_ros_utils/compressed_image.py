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

"""sensor_msgs/CompressedImage payloads as image_transport's `compressed` plugin writes them.

ROS users know `camera/image_raw/compressed` from image_transport: the
message's `format` names the original encoding, the codec and the encoding
of the compressed pixels, and `data` holds a JPEG or PNG file. This module
reproduces the publisher side and reads the subscriber side of that plugin
without ROS (the node copies `format` and `data` into the message):

    "<encoding>; jpeg compressed bgr8"   colour images (rgb8, bgr8, rgba8, bgra8)
    "mono8; jpeg compressed mono8"       grey images
    "<encoding>; png compressed bgr8"    colour images
    "mono8; png compressed "             grey images (the plugin names no target,
                                         so the string ends with a space)

Colour is always compressed in BGR order and alpha dropped; decoding turns
it back into the original encoding (alpha 255), as the subscriber does.
Formats without ';' ("jpeg", "png"), written by old versions of the plugin,
are read with mono8 or bgr8 inferred from the decoded channels.
TIFF and compressedDepth payloads are refused with a clear error.

Source of the strings and defaults (read, not copied): ros-perception/
image_transport_plugins, branch rolling, commit 7404d772b66f586f5f56e568671ae20e8a64bc7e,
compressed_image_transport/src/compressed_publisher.cpp (format strings,
`jpeg_quality` default 95 in [1, 100], `png_level` default 3 in [0, 9],
`format` default "jpeg") and compressed_subscriber.cpp (parsing, colour
conversion back to the original encoding).

No rclpy import. OpenCV does the coding (cv2.imencode / cv2.imdecode).
"""

from typing import NamedTuple

import cv2
import numpy as np

from .image_cdr import PIXEL_FORMATS
from .param_spec import ParamSpec

CODECS = ('jpeg', 'png')
DEFAULT_CODEC = 'jpeg'
DEFAULT_JPEG_QUALITY = 95  # compressed_publisher.cpp: "Default to OpenCV default of 95"
JPEG_QUALITY_RANGE = (1, 100)
DEFAULT_PNG_LEVEL = 3  # compressed_publisher.cpp: "Default to OpenCV default of 3"
PNG_LEVEL_RANGE = (0, 9)

#: Parameters a node publishing camera/image_raw/compressed declares (names as the plugin's).
COMPRESSION_SPECS = (
    ParamSpec('compressed_format', DEFAULT_CODEC,
              'Codec of camera/image_raw/compressed (image_transport "format")', choices=CODECS),
    ParamSpec('jpeg_quality', DEFAULT_JPEG_QUALITY, 'JPEG quality (higher: better, larger)',
              '', *JPEG_QUALITY_RANGE),
    ParamSpec('png_level', DEFAULT_PNG_LEVEL, 'PNG compression level (higher: smaller, slower)',
              '', *PNG_LEVEL_RANGE),
)

#: Encodings this module compresses -> conversion to what OpenCV codes (BGR or grey).
_TO_CODED = {
    'rgb8': cv2.COLOR_RGB2BGR, 'bgr8': None, 'rgba8': cv2.COLOR_RGBA2BGR,
    'bgra8': cv2.COLOR_BGRA2BGR, 'mono8': None,
}
#: (original encoding, compressed encoding) -> conversion of the decoded pixels back.
_FROM_CODED = {
    ('rgb8', 'bgr8'): cv2.COLOR_BGR2RGB, ('rgba8', 'bgr8'): cv2.COLOR_BGR2RGBA,
    ('bgra8', 'bgr8'): cv2.COLOR_BGR2BGRA, ('bgr8', 'bgr8'): None,
    ('rgb8', 'rgb8'): None, ('bgr8', 'rgb8'): cv2.COLOR_RGB2BGR,
    ('rgba8', 'rgb8'): cv2.COLOR_RGB2RGBA, ('bgra8', 'rgb8'): cv2.COLOR_RGB2BGRA,
    ('mono8', 'mono8'): None, ('mono8', ''): None,
}
_MAGIC = {'jpeg': b'\xff\xd8\xff', 'png': b'\x89PNG\r\n\x1a\n'}
_EXTENSIONS = {'jpeg': '.jpg', 'png': '.png'}


class CompressedImageError(ValueError):
    """A format string, image or payload that cannot be coded (the text says why)."""


class CompressedFormat(NamedTuple):
    """A parsed `format`: original encoding, codec, encoding of the compressed pixels.

    For old formats without ';' encoding and compressed_encoding are ''.
    """

    encoding: str
    codec: str
    compressed_encoding: str


class Compressed(NamedTuple):
    """What goes into a sensor_msgs/CompressedImage besides the header."""

    format: str
    data: bytes


class Decoded(NamedTuple):
    """Pixels (height, width, channels) uint8, in the order of `encoding`."""

    pixels: np.ndarray
    encoding: str


def format_string(encoding: str, codec: str) -> str:
    """Return the `format` the compressed plugin writes for an `encoding` image `codec` codes."""
    _check_encoding(encoding)
    _check_codec(codec)
    grey = encoding == 'mono8'
    if codec == 'jpeg':
        return f'{encoding}; jpeg compressed {"mono8" if grey else "bgr8"}'
    return f'{encoding}; png compressed {"" if grey else "bgr8"}'


def parse_format(text: str) -> CompressedFormat:
    """Split a `format` string into (encoding, codec, compressed_encoding); error if unknown."""
    if not isinstance(text, str):
        raise CompressedImageError(f'format must be a string, got {text!r}')
    if ';' not in text:
        codec = text.strip()
        if codec in CODECS:
            return CompressedFormat('', codec, '')
        raise CompressedImageError(_unknown(text))
    encoding, rest = (part.strip() for part in text.split(';', 1))
    words = rest.split()
    if len(words) >= 1 and words[0] == 'compressedDepth':
        raise CompressedImageError(f'format {text!r} is a compressedDepth (depth image) '
                                   'payload; only the compressed plugin is supported')
    if len(words) not in (2, 3) or words[1] != 'compressed':
        raise CompressedImageError(_unknown(text))
    codec = words[0]
    if codec not in CODECS:
        raise CompressedImageError(f'format {text!r}: codec {codec!r} is not supported; '
                                   f'supported: {", ".join(CODECS)}')
    target = words[2] if len(words) == 3 else ''
    if (encoding, target) not in _FROM_CODED:
        raise CompressedImageError(
            f'format {text!r}: {encoding!r} compressed as {target or "(unnamed)"!r} is not '
            f'supported; encodings: {", ".join(_TO_CODED)}')
    return CompressedFormat(encoding, codec, target)


def encode(pixels, encoding: str, codec: str = DEFAULT_CODEC,
           jpeg_quality: int = DEFAULT_JPEG_QUALITY,
           png_level: int = DEFAULT_PNG_LEVEL) -> Compressed:
    """Compress an image (height, width, channels) uint8 of `encoding` as the plugin does.

    Strided views (padded rows, e.g. image_cdr's pixels) are accepted.
    jpeg_quality in [1, 100], png_level in [0, 9] (the plugin's ranges).
    """
    channels, conversion = _check_encoding(encoding)
    _check_codec(codec)
    pixels = np.asarray(pixels)
    if pixels.ndim == 2 and channels == 1:
        pixels = pixels[:, :, None]
    if pixels.dtype != np.uint8 or pixels.ndim != 3 or pixels.shape[2] != channels \
            or 0 in pixels.shape:
        raise CompressedImageError(
            f'{encoding} needs a non-empty (height, width, {channels}) uint8 array, got '
            f'shape {pixels.shape} of {pixels.dtype}')
    if codec == 'jpeg':
        params = [cv2.IMWRITE_JPEG_QUALITY, _check_level('jpeg_quality', jpeg_quality,
                                                         JPEG_QUALITY_RANGE)]
    else:
        params = [cv2.IMWRITE_PNG_COMPRESSION, _check_level('png_level', png_level,
                                                            PNG_LEVEL_RANGE)]
    coded = pixels[:, :, 0] if channels == 1 else pixels
    if conversion is not None:
        coded = cv2.cvtColor(coded, conversion)
    ok, data = cv2.imencode(_EXTENSIONS[codec], coded, params)
    if not ok:  # pragma: no cover - OpenCV reports failures by exception in practice
        raise CompressedImageError(f'OpenCV could not encode a {pixels.shape} image as {codec}')
    return Compressed(format_string(encoding, codec), data.tobytes())


def decode(data, format_text: str) -> Decoded:
    """Decompress a CompressedImage payload back to (pixels, encoding).

    Colour comes back in the original encoding (alpha 255 for rgba8/bgra8);
    grey as (height, width, 1). Raises CompressedImageError for an unknown
    format, data that is not the codec's file, or channels that disagree.
    """
    parsed = parse_format(format_text)
    raw = np.frombuffer(data, dtype=np.uint8)
    magic = _MAGIC[parsed.codec]
    if raw[:len(magic)].tobytes() != magic:
        raise CompressedImageError(f'format {format_text!r} says {parsed.codec}, but the '
                                   f'{raw.size} B of data do not start like a {parsed.codec} '
                                   'file')
    pixels = cv2.imdecode(raw, cv2.IMREAD_UNCHANGED)
    if pixels is None or pixels.dtype != np.uint8:
        raise CompressedImageError(f'the {raw.size} B of {parsed.codec} data do not decode to '
                                   'an 8-bit image (corrupt or truncated)')
    channels = 1 if pixels.ndim == 2 else pixels.shape[2]
    encoding, target = parsed.encoding, parsed.compressed_encoding
    if not encoding:  # old format string: the channels tell
        encoding = target = {1: 'mono8', 3: 'bgr8'}.get(channels, '')
        if not encoding:
            raise CompressedImageError(f'{channels}-channel {parsed.codec} with format '
                                       f'{format_text!r} cannot be given an encoding')
    expected = 1 if encoding == 'mono8' else 3
    if channels != expected:
        raise CompressedImageError(f'format {format_text!r} promises {expected} channel(s), the '
                                   f'{parsed.codec} data has {channels}')
    if channels == 1:
        return Decoded(pixels.reshape(pixels.shape + (1,)), encoding)
    conversion = _FROM_CODED[(encoding, target)]
    if conversion is not None:
        pixels = cv2.cvtColor(pixels, conversion)
    return Decoded(pixels, encoding)


def _check_encoding(encoding):
    """(channels, colour conversion before coding) of a supported encoding."""
    try:
        return PIXEL_FORMATS[encoding][0], _TO_CODED[encoding]
    except (KeyError, TypeError):
        raise CompressedImageError(f'encoding {encoding!r} is not supported; supported: '
                                   f'{", ".join(_TO_CODED)}') from None


def _check_codec(codec):
    if codec not in CODECS:
        raise CompressedImageError(f'codec {codec!r} is not supported; supported: '
                                   f'{", ".join(CODECS)}')


def _check_level(name, value, bounds):
    if not isinstance(value, (int, np.integer)) or isinstance(value, bool) \
            or not bounds[0] <= value <= bounds[1]:
        raise CompressedImageError(f'{name} must be an integer in [{bounds[0]}, {bounds[1]}], '
                                   f'got {value!r}')
    return int(value)


def _unknown(text):
    return (f'unknown format {text!r}: expected "<encoding>; jpeg compressed <encoding>", '
            '"<encoding>; png compressed <encoding>", "jpeg" or "png"')
