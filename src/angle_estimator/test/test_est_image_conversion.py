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

import numpy as np
import pytest

from angle_estimator.image_conversion import ImageFormatError, image_to_rgb, image_view


def _rgb_reference(height=5, width=7, seed=0):
    return np.random.default_rng(seed).integers(0, 256, (height, width, 3), dtype=np.uint8)


def _pack(rgb, encoding, pad=0):
    """Message data of `rgb` in `encoding` with `pad` bytes after each row."""
    height, width, _ = rgb.shape
    if encoding in ('bgr8', 'bgra8'):
        pixels = rgb[:, :, ::-1]
    else:
        pixels = rgb
    if encoding.endswith('a8'):
        alpha = np.full((height, width, 1), 77, np.uint8)
        pixels = np.concatenate([pixels, alpha], axis=2)
    rows = pixels.reshape(height, -1)
    rows = np.concatenate([rows, np.full((height, pad), 0xEE, np.uint8)], axis=1)
    return rows.tobytes(), rows.shape[1]


@pytest.mark.parametrize('encoding', ['rgb8', 'bgr8', 'rgba8', 'bgra8'])
@pytest.mark.parametrize('pad', [0, 3, 64])
def test_every_encoding_and_row_padding_gives_the_same_rgb(encoding, pad):
    rgb = _rgb_reference()
    data, step = _pack(rgb, encoding, pad)
    out = image_to_rgb(rgb.shape[0], rgb.shape[1], encoding, step, 0, data)
    assert out.shape == rgb.shape and out.dtype == np.uint8
    np.testing.assert_array_equal(out, rgb)


def test_conversion_is_a_view_of_the_message_data_not_a_copy():
    rgb = _rgb_reference()
    data, step = _pack(rgb, 'bgr8', 16)
    buffer = bytearray(data)
    out = image_to_rgb(5, 7, 'bgr8', step, 0, buffer)
    assert np.shares_memory(out, np.frombuffer(buffer, np.uint8))
    view = image_view(5, 7, 'bgr8', step, 0, buffer)
    assert view.order == 'bgr' and not view.pixels.flags.writeable


def test_array_data_as_in_rclpy_messages_is_accepted():
    import array
    rgb = _rgb_reference()
    data, step = _pack(rgb, 'rgb8')
    out = image_to_rgb(5, 7, 'rgb8', step, 1, array.array('B', data))  # 8 bit: order irrelevant
    np.testing.assert_array_equal(out, rgb)


@pytest.mark.parametrize('encoding', ['mono8', 'mono16', '16UC1', 'yuv422', ''])
def test_other_encodings_are_refused_by_name(encoding):
    with pytest.raises(ImageFormatError, match='unsupported encoding'):
        image_to_rgb(2, 2, encoding, 6, 0, bytes(12))


def test_mono_refusal_says_why():
    with pytest.raises(ImageFormatError, match='no colour'):
        image_to_rgb(2, 2, 'mono8', 2, 0, bytes(4))


@pytest.mark.parametrize('height, width, step, length, match', [
    (2, 2, 6, 11, 'data length 11 B does not match height \\* step = 2 \\* 6 = 12'),
    (2, 2, 6, 13, 'data length 13'),
    (2, 2, 5, 10, 'step 5 B is smaller than width \\* channels'),
    (0, 2, 6, 0, 'empty image'),
    (2, 0, 0, 0, 'empty image'),
])
def test_inconsistent_sizes_are_refused_with_the_numbers(height, width, step, length, match):
    with pytest.raises(ImageFormatError, match=match):
        image_to_rgb(height, width, 'rgb8', step, 0, bytes(length))


@pytest.mark.parametrize('flag', [2, -1, 'yes', 0.5])
def test_is_bigendian_must_be_a_flag(flag):
    with pytest.raises(ImageFormatError, match='is_bigendian'):
        image_to_rgb(1, 1, 'rgb8', 3, flag, bytes(3))


def test_image_format_error_is_a_value_error():
    assert issubclass(ImageFormatError, ValueError)
