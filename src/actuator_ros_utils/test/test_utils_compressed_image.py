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

"""compressed_image: image_transport's format strings, PNG lossless, JPEG error bounded."""

import cv2
import numpy as np
import pytest
from numpy.testing import assert_array_equal

from actuator_ros_utils.compressed_image import (COMPRESSION_SPECS, DEFAULT_JPEG_QUALITY,
                                                 DEFAULT_PNG_LEVEL, CompressedFormat,
                                                 CompressedImageError, decode, encode,
                                                 format_string, parse_format)
from actuator_ros_utils.image_cdr import ImageCdrWriter, decode_image
from actuator_ros_utils.param_spec import check_value

CHANNELS = {'rgb8': 3, 'bgr8': 3, 'rgba8': 4, 'bgra8': 4, 'mono8': 1}

# What compressed_publisher.cpp (image_transport_plugins, rolling) puts into `format`:
# encoding + "; jpeg compressed " + ("bgr8" colour | "mono8" grey), and
# encoding + "; png compressed " + ("bgr8" colour | nothing for grey).
PLUGIN_FORMATS = {
    ('rgb8', 'jpeg'): 'rgb8; jpeg compressed bgr8',
    ('bgr8', 'jpeg'): 'bgr8; jpeg compressed bgr8',
    ('rgba8', 'jpeg'): 'rgba8; jpeg compressed bgr8',
    ('bgra8', 'jpeg'): 'bgra8; jpeg compressed bgr8',
    ('mono8', 'jpeg'): 'mono8; jpeg compressed mono8',
    ('rgb8', 'png'): 'rgb8; png compressed bgr8',
    ('bgr8', 'png'): 'bgr8; png compressed bgr8',
    ('rgba8', 'png'): 'rgba8; png compressed bgr8',
    ('bgra8', 'png'): 'bgra8; png compressed bgr8',
    ('mono8', 'png'): 'mono8; png compressed ',
}


def scene(height=120, width=160, encoding='rgb8'):
    """Draw a camera-like frame: grey background, a light body, red/blue discs, anti-aliased."""
    rgb = np.empty((height, width, 3), np.uint8)
    rgb[:] = (80, 85, 90)
    cv2.line(rgb, (width // 2, height - 20), (width // 2 + 25, 20), (205, 195, 170), 8,
             cv2.LINE_AA)
    cv2.circle(rgb, (width // 2, height - 20), 6, (30, 60, 220), -1, cv2.LINE_AA)
    cv2.circle(rgb, (width // 2 + 25, 20), 6, (220, 30, 30), -1, cv2.LINE_AA)
    if encoding == 'mono8':
        return cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)[:, :, None]
    order = rgb if encoding.startswith('rgb') else rgb[:, :, ::-1]
    if CHANNELS[encoding] == 4:
        order = np.concatenate([order, np.full((height, width, 1), 255, np.uint8)], axis=2)
    return np.ascontiguousarray(order)


@pytest.mark.parametrize('encoding, codec', sorted(PLUGIN_FORMATS))
def test_format_strings_are_the_plugins(encoding, codec):
    text = PLUGIN_FORMATS[(encoding, codec)]
    assert format_string(encoding, codec) == text
    assert encode(scene(encoding=encoding), encoding, codec).format == text
    target = '' if text.endswith(' ') else text.rsplit(' ', 1)[1]
    assert parse_format(text) == CompressedFormat(encoding, codec, target)


@pytest.mark.parametrize('text, parsed', [
    ('jpeg', ('', 'jpeg', '')),  # old plugin versions: no encoding in the string
    ('png', ('', 'png', '')),
    ('rgb8; jpeg compressed rgb8', ('rgb8', 'jpeg', 'rgb8')),  # the subscriber reads RGB too
    ('bgr8;jpeg compressed bgr8', ('bgr8', 'jpeg', 'bgr8')),
    ('mono8; png compressed', ('mono8', 'png', '')),
])
def test_other_formats_the_subscriber_reads(text, parsed):
    assert parse_format(text) == parsed


@pytest.mark.parametrize('text, match', [
    ('', 'unknown format'),
    ('tiff', 'unknown format'),
    ('rgb8', 'unknown format'),
    ('rgb8; jpeg', 'unknown format'),
    ('rgb8; jpeg compressed bgr8 extra', 'unknown format'),
    ('rgb8; tiff compressed ', "codec 'tiff' is not supported"),
    ('16UC1; compressedDepth png', 'compressedDepth'),
    ('rgb16; png compressed bgr16', "'rgb16' compressed as 'bgr16' is not supported"),
    ('yuv422; jpeg compressed bgr8', "'yuv422' compressed as 'bgr8'"),
    (None, 'must be a string'),
])
def test_unknown_formats_are_rejected(text, match):
    with pytest.raises(CompressedImageError, match=match):
        parse_format(text)
    assert issubclass(CompressedImageError, ValueError)


@pytest.mark.parametrize('encoding', sorted(CHANNELS))
@pytest.mark.parametrize('level', [0, DEFAULT_PNG_LEVEL, 9])
@pytest.mark.parametrize('size', [(1, 1), (13, 17), (120, 160)])
def test_png_round_trip_is_lossless(encoding, level, size):
    rng = np.random.default_rng(level)
    pixels = rng.integers(0, 256, size + (CHANNELS[encoding],), dtype=np.uint8)
    if CHANNELS[encoding] == 4:
        pixels[..., 3] = 255  # the plugin drops alpha; it comes back opaque
    compressed = encode(pixels, encoding, 'png', png_level=level)
    decoded = decode(compressed.data, compressed.format)
    assert decoded.encoding == encoding
    assert_array_equal(decoded.pixels, pixels)


def test_png_level_trades_size_not_content():
    pixels = scene()
    sizes = [len(encode(pixels, 'rgb8', 'png', png_level=level).data) for level in (0, 9)]
    assert sizes[1] < sizes[0]


def test_padded_rows_from_a_cdr_frame_encode_as_the_pixels():
    writer = ImageCdrWriter(13, 17, 'bgr8', step=17 * 3 + 5)
    writer.pixels[:] = scene(13, 17, 'bgr8')
    view = decode_image(writer.to_bytes()).pixels  # read-only, strided
    compressed = encode(view, 'bgr8', 'png')
    assert_array_equal(decode(compressed.data, compressed.format).pixels, view)


def marker_centre_px(pixels, encoding, colour):
    """Centroid (x, y) [px] of the red or blue disc: channel minus green, above 60."""
    index = {'red': 0, 'blue': 2}[colour]
    if encoding.startswith('bgr'):
        index = 2 - index
    weight = np.clip(pixels[..., index].astype(float) - pixels[..., 1], 0, None)
    weight[weight < 60] = 0
    ys, xs = np.mgrid[:pixels.shape[0], :pixels.shape[1]]
    return np.array([(weight * xs).sum(), (weight * ys).sum()]) / weight.sum()


@pytest.mark.parametrize('encoding', sorted(CHANNELS))
def test_jpeg_error_is_bounded_at_the_default_quality(encoding):
    pixels = scene(encoding=encoding)
    compressed = encode(pixels, encoding)  # jpeg at quality 95 by default
    decoded = decode(compressed.data, compressed.format)
    assert decoded.encoding == encoding and decoded.pixels.shape == pixels.shape
    error = np.abs(decoded.pixels.astype(int) - pixels.astype(int))
    # Measured on this scene (colour): mean 0.72, 99th percentile 8 grey levels; the
    # largest errors (up to 61) sit on the red/blue edges, where JPEG halves chroma.
    assert error.mean() < 1.5
    assert np.percentile(error, 99) <= 16
    assert len(compressed.data) < pixels.nbytes / 5
    if encoding != 'mono8':  # what the estimator uses: the markers' centres barely move
        for colour in ('red', 'blue'):
            shift = marker_centre_px(decoded.pixels, encoding, colour) \
                - marker_centre_px(pixels, encoding, colour)
            assert np.hypot(*shift) < 0.25, f'{colour} marker moved {shift} px'  # 0.06 measured


def test_jpeg_quality_trades_size_for_error():
    pixels = scene()
    results = []
    for quality in (30, DEFAULT_JPEG_QUALITY):
        compressed = encode(pixels, 'rgb8', 'jpeg', jpeg_quality=quality)
        error = np.abs(decode(compressed.data, compressed.format).pixels.astype(int) - pixels)
        results.append((len(compressed.data), error.mean()))
    (small, coarse), (large, fine) = results
    assert small < large and coarse > fine


@pytest.mark.parametrize('encoding, red_index', [('rgb8', 0), ('bgr8', 2), ('rgba8', 0),
                                                 ('bgra8', 2)])
@pytest.mark.parametrize('codec', ['jpeg', 'png'])
def test_colour_order_survives(encoding, red_index, codec):
    pixels = np.zeros((16, 16, CHANNELS[encoding]), np.uint8)
    pixels[..., red_index] = 255
    if CHANNELS[encoding] == 4:
        pixels[..., 3] = 255
    decoded = decode(*encode(pixels, encoding, codec)[::-1]).pixels
    assert decoded[..., red_index].min() > 240 and decoded[..., 1].max() < 15
    assert decoded[..., 2 - red_index].max() < 15


def test_decodes_what_opencv_writes_in_bgr_as_the_plugin_does():
    """The plugin's payload is a BGR file; an rgb8 frame must come back as RGB."""
    rgb = scene()
    ok, data = cv2.imencode('.png', cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
    assert ok
    assert_array_equal(decode(data.tobytes(), 'rgb8; png compressed bgr8').pixels, rgb)
    rgba = decode(data.tobytes(), 'rgba8; png compressed bgr8').pixels
    assert_array_equal(rgba[..., :3], rgb)
    assert (rgba[..., 3] == 255).all()


def test_old_formats_get_the_encoding_from_the_channels():
    grey = scene(encoding='mono8')
    ok, data = cv2.imencode('.jpg', grey[:, :, 0])
    decoded = decode(data.tobytes(), 'jpeg')
    assert decoded.encoding == 'mono8' and decoded.pixels.shape == grey.shape
    ok, data = cv2.imencode('.png', scene(encoding='bgr8'))
    decoded = decode(data.tobytes(), 'png')
    assert decoded.encoding == 'bgr8'
    assert_array_equal(decoded.pixels, scene(encoding='bgr8'))


@pytest.mark.parametrize('args, kwargs, match', [
    ((np.zeros((4, 4, 3), np.uint8), 'yuv422'), {}, "encoding 'yuv422' is not supported"),
    ((np.zeros((4, 4, 3), np.uint8), 'rgb8', 'tiff'), {}, "codec 'tiff'"),
    ((np.zeros((4, 4, 4), np.uint8), 'rgb8'), {}, r'shape \(4, 4, 4\)'),
    ((np.zeros((4, 4, 3), np.uint16), 'rgb8'), {}, 'uint16'),
    ((np.zeros((0, 4, 3), np.uint8), 'rgb8'), {}, 'non-empty'),
    ((np.zeros((4, 4, 3), np.uint8), 'rgb8'), dict(jpeg_quality=0), r'jpeg_quality .*\[1, 100\]'),
    ((np.zeros((4, 4, 3), np.uint8), 'rgb8'), dict(jpeg_quality=95.0), 'jpeg_quality'),
    ((np.zeros((4, 4, 3), np.uint8), 'rgb8', 'png'), dict(png_level=10), r'png_level .*\[0, 9\]'),
])
def test_encode_rejects_bad_input(args, kwargs, match):
    with pytest.raises(CompressedImageError, match=match):
        encode(*args, **kwargs)


def test_mono_accepts_two_dimensional_arrays():
    grey = scene(encoding='mono8')
    compressed = encode(grey[:, :, 0], 'mono8', 'png')
    assert_array_equal(decode(compressed.data, compressed.format).pixels, grey)


def test_decode_rejects_data_that_is_not_what_the_format_says():
    png = encode(scene(), 'rgb8', 'png')
    jpeg = encode(scene(), 'rgb8', 'jpeg')
    with pytest.raises(CompressedImageError, match='says jpeg, but the .* B of data'):
        decode(png.data, 'rgb8; jpeg compressed bgr8')
    with pytest.raises(CompressedImageError, match='corrupt or truncated'):
        decode(png.data[:40], png.format)
    with pytest.raises(CompressedImageError, match='corrupt or truncated'):
        decode(jpeg.data[:3] + bytes(200), jpeg.format)
    grey = encode(scene(encoding='mono8'), 'mono8', 'png')
    with pytest.raises(CompressedImageError, match='promises 3 channel'):
        decode(grey.data, 'rgb8; png compressed bgr8')
    with pytest.raises(CompressedImageError, match='promises 1 channel'):
        decode(png.data, 'mono8; png compressed ')
    with pytest.raises(CompressedImageError, match='unknown format'):
        decode(png.data, 'webp')


def test_parameter_specs_use_the_plugins_defaults_and_ranges():
    specs = {spec.name: spec for spec in COMPRESSION_SPECS}
    assert specs['jpeg_quality'].default == 95 and specs['png_level'].default == 3
    assert specs['compressed_format'].default == 'jpeg'
    assert check_value(specs['jpeg_quality'], 101) and check_value(specs['png_level'], -1)
    assert check_value(specs['compressed_format'], 'tiff')
    assert not check_value(specs['jpeg_quality'], 1) and not check_value(specs['png_level'], 9)
