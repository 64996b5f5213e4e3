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

"""image_cdr against rclpy's own serialization, a CDR reference built by hand, and bad input."""

import struct

import numpy as np
import pytest
from numpy.testing import assert_array_equal
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import Image

from actuator_ros_utils.image_cdr import (_ENCAPSULATION_NAMES, _ENCAPSULATIONS, HEADER_SIZE,
                                          PIXEL_FORMATS, CdrImage, ImageCdrError,
                                          ImageCdrWriter, Stamp, _pixel_view, decode_image)

# The estimator accepts rgb8, bgr8, rgba8, bgra8 (angle_estimator.image_conversion);
# mono8 and the 16-bit ones are read for other consumers (recorders, viewers).
PROJECT_ENCODINGS = ('rgb8', 'bgr8', 'rgba8', 'bgra8')
ENCODINGS = PROJECT_ENCODINGS + ('mono8', 'mono16', 'rgb16')
SIZES = ((1, 1), (13, 17), (48, 64))  # (height, width): odd, tiny and a small even one
LONG_FRAME_ID = 'camera/' + 'x' * 300 + '/optical_frame'


def random_pixels(shape, encoding, seed=0):
    rng = np.random.default_rng(seed)
    if PIXEL_FORMATS[encoding][1] == 2:
        return rng.integers(0, 2**16, shape, dtype=np.uint16)
    return rng.integers(0, 256, shape, dtype=np.uint8)


def row_bytes(pixels, is_bigendian):
    """One image row as bytes in the frame's own byte order."""
    if pixels.dtype.itemsize == 2:
        pixels = pixels.astype('>u2' if is_bigendian else '<u2')
    return pixels.tobytes()


def image_message(pixels, encoding, frame_id='camera_optical_frame', pad=0, stamp=(12, 345),
                  is_bigendian=0):
    """Build an rclpy Image of `pixels` (H, W, C), rows padded by `pad` bytes of 0xEE."""
    height, width = pixels.shape[:2]
    msg = Image()
    msg.header.stamp.sec, msg.header.stamp.nanosec = stamp
    msg.header.frame_id = frame_id
    msg.height, msg.width, msg.encoding, msg.is_bigendian = height, width, encoding, is_bigendian
    rows = [row_bytes(pixels[r], is_bigendian) + b'\xee' * pad for r in range(height)]
    msg.step = len(rows[0])
    msg.data = b''.join(rows)
    return msg


def reference_cdr(msg, order):
    """CDR of `msg` built field by field with struct ('<' or '>'), zero padding.

    Returns (bytes, padding offsets). Independent of image_cdr: the test below
    checks it against rclpy for little-endian, then uses it for big-endian.
    """
    out = bytearray(b'\x00\x01\x00\x00' if order == '<' else b'\x00\x00\x00\x00')
    padding = []

    def align(size):
        while (len(out) - 4) % size:
            padding.append(len(out))
            out.append(0)

    def u32(value, fmt='I'):
        align(4)
        out.extend(struct.pack(order + fmt, value))

    def string(text):
        raw = text.encode('utf-8') + b'\x00'
        u32(len(raw))
        out.extend(raw)

    u32(msg.header.stamp.sec, 'i')
    u32(msg.header.stamp.nanosec)
    string(msg.header.frame_id)
    u32(msg.height)
    u32(msg.width)
    string(msg.encoding)
    out.append(msg.is_bigendian)
    u32(msg.step)
    u32(len(msg.data))
    out.extend(bytes(msg.data))
    return bytes(out), padding


def assert_fields(image: CdrImage, msg, pixels):
    assert image.stamp == (msg.header.stamp.sec, msg.header.stamp.nanosec)
    assert image.frame_id == msg.header.frame_id
    assert (image.height, image.width, image.encoding) == (msg.height, msg.width, msg.encoding)
    assert (image.is_bigendian, image.step) == (msg.is_bigendian, msg.step)
    assert bytes(image.data) == bytes(msg.data)
    assert image.pixels.shape == pixels.shape
    assert_array_equal(image.pixels, pixels)


CASES = [(enc, size, pad) for enc in ENCODINGS for size in SIZES for pad in (0, 3)]


@pytest.mark.parametrize('encoding, size, pad', CASES)
def test_reads_what_rclpy_serializes(encoding, size, pad):
    shape = size + (PIXEL_FORMATS[encoding][0],)
    pixels = random_pixels(shape, encoding)
    msg = image_message(pixels, encoding, pad=pad)
    image = decode_image(serialize_message(msg))
    assert_fields(image, msg, pixels)
    if pad:  # the padding is skipped, not read as pixels
        assert image.step == pixels.shape[1] * shape[2] * PIXEL_FORMATS[encoding][1] + pad


@pytest.mark.parametrize('encoding, size, pad', CASES)
def test_writer_output_is_what_rclpy_reads(encoding, size, pad):
    shape = size + (PIXEL_FORMATS[encoding][0],)
    pixels = random_pixels(shape, encoding, seed=1)
    row = shape[1] * shape[2] * PIXEL_FORMATS[encoding][1]
    writer = ImageCdrWriter(size[0], size[1], encoding, frame_id='cam', step=row + pad)
    writer.pixels[:] = pixels
    writer.set_stamp(-3, 999_999_999)
    back = deserialize_message(writer.to_bytes(), Image)
    expected = image_message(pixels, encoding, frame_id='cam', stamp=(-3, 999_999_999))
    assert (back.header.stamp.sec, back.header.stamp.nanosec) == (-3, 999_999_999)
    assert back.header.frame_id == 'cam'
    assert (back.height, back.width, back.encoding, back.step) == (*size, encoding, row + pad)
    data = np.frombuffer(bytes(back.data), np.uint8).reshape(size[0], row + pad)
    assert_array_equal(data[:, :row].ravel(), np.frombuffer(expected.data, np.uint8))
    assert not data[:, row:].any(), 'row padding must be zero'


@pytest.mark.parametrize('frame_id', ['', 'a', 'abc', 'abcd', 'camera_optical_frame',
                                      LONG_FRAME_ID, 'kamera_\u00f6ptical'])
@pytest.mark.parametrize('encoding', PROJECT_ENCODINGS + ('mono8',))
def test_byte_layout_equals_rclpy_except_padding(frame_id, encoding):
    """Every non-padding byte equals rclpy's, for each alignment the strings cause."""
    shape = (13, 17, PIXEL_FORMATS[encoding][0])
    pixels = random_pixels(shape, encoding, seed=2)
    msg = image_message(pixels, encoding, frame_id=frame_id, stamp=(1_700_000_000, 5))
    ours = ImageCdrWriter(13, 17, encoding, frame_id=frame_id).serialize(1_700_000_000, 5,
                                                                          pixels)
    reference, padding = reference_cdr(msg, '<')
    theirs = bytearray(serialize_message(msg))
    for offset in padding:  # rclpy leaves alignment padding unspecified
        theirs[offset] = 0
    assert ours == reference == bytes(theirs)
    assert deserialize_message(ours, Image) == msg
    assert_fields(decode_image(ours), msg, pixels)


@pytest.mark.parametrize('encoding', ENCODINGS)
@pytest.mark.parametrize('frame_id', ['', 'abc', LONG_FRAME_ID])
def test_reads_big_endian_cdr(encoding, frame_id):
    shape = (13, 17, PIXEL_FORMATS[encoding][0])
    pixels = random_pixels(shape, encoding, seed=3)
    msg = image_message(pixels, encoding, frame_id=frame_id, pad=1,
                        stamp=(-2**31, 2**32 - 1))
    big, _ = reference_cdr(msg, '>')
    little = serialize_message(msg)
    assert big[:2] == b'\x00\x00' and big != little
    assert_fields(decode_image(big), msg, pixels)
    assert_fields(decode_image(little), msg, pixels)


@pytest.mark.parametrize('cdr_order', ['<', '>'])
def test_sixteen_bit_pixels_follow_is_bigendian_not_the_cdr_order(cdr_order):
    pixels = random_pixels((5, 7, 1), 'mono16', seed=4)
    msg = image_message(pixels, 'mono16', is_bigendian=1)
    image = decode_image(reference_cdr(msg, cdr_order)[0])
    assert image.pixels.dtype == np.dtype('>u2')
    assert_array_equal(image.pixels, pixels)


def test_pixels_are_a_view_of_the_buffer():
    pixels = random_pixels((6, 5, 3), 'rgb8')
    buffer = serialize_message(image_message(pixels, 'rgb8', pad=2))
    image = decode_image(buffer)
    assert np.shares_memory(image.pixels, np.frombuffer(buffer, np.uint8))
    assert not image.pixels.flags.writeable  # bytes are immutable; so is the view
    mutable = bytearray(buffer)
    view = decode_image(mutable).pixels
    mutable[-1] ^= 0xFF  # row padding of the last row: not part of the pixels
    mutable[-3] ^= 0xFF  # last pixel's blue byte
    assert view[-1, -1, 2] == pixels[-1, -1, 2] ^ 0xFF
    assert_array_equal(view[:-1], pixels[:-1])


def test_reads_memoryview_and_default_message():
    image = decode_image(memoryview(serialize_message(Image())))
    assert (image.height, image.width, image.encoding, image.frame_id) == (0, 0, '', '')
    assert image.pixels is None and len(image.data) == 0 and image.stamp.nanoseconds == 0


@pytest.mark.parametrize('height, width, step', [(0, 5, 15), (5, 0, 0)])
def test_empty_images_give_empty_views(height, width, step):
    msg = Image(height=height, width=width, encoding='rgb8', step=step)
    assert decode_image(serialize_message(msg)).pixels.shape == (height, width, 3)


def test_stamp_in_nanoseconds_round_trips():
    writer = ImageCdrWriter(1, 1, 'mono8')
    writer.set_stamp_ns(1_700_000_000_123_456_789)
    assert decode_image(writer.buffer).stamp == (1_700_000_000, 123_456_789)
    assert decode_image(writer.buffer).stamp.nanoseconds == 1_700_000_000_123_456_789


def test_writer_reuses_one_buffer_and_changes_only_stamp_and_pixels():
    writer = ImageCdrWriter(4, 3, 'bgr8', frame_id='cam', step=12)
    buffer, before = writer.buffer, bytes(writer.buffer)
    first = writer.serialize(1, 2, np.full((4, 3, 3), 7, np.uint8))
    second = writer.serialize(3, 4, np.full((4, 3, 3), 9, np.uint8))
    assert writer.buffer is buffer and isinstance(first, bytes) and first != second
    changed = [i for i, (a, b) in enumerate(zip(before, second)) if a != b]
    stamp = set(range(4, 12))
    pixel_bytes = {writer.data_offset + r * 12 + c for r in range(4) for c in range(9)}
    assert set(changed) <= stamp | pixel_bytes and pixel_bytes <= set(changed)
    assert decode_image(first).stamp == (1, 2) and (decode_image(first).pixels == 7).all()


def test_writer_pixels_are_inside_the_outgoing_buffer():
    writer = ImageCdrWriter(2, 2, 'rgb8')
    assert np.shares_memory(writer.pixels, np.frombuffer(writer.buffer, np.uint8))
    writer.pixels[1, 1] = (1, 2, 3)
    assert writer.to_bytes()[-3:] == b'\x01\x02\x03'


@pytest.mark.parametrize('kwargs, match', [
    (dict(height=0, width=4, encoding='rgb8'), 'height'),
    (dict(height=4, width=-1, encoding='rgb8'), 'width'),
    (dict(height=4, width=4.0, encoding='rgb8'), 'width'),
    (dict(height=4, width=4, encoding='yuv422'), 'unsupported encoding'),
    (dict(height=4, width=4, encoding='rgb8', step=11), 'step'),
    (dict(height=4, width=4, encoding='rgb8', is_bigendian=2), 'is_bigendian'),
])
def test_writer_rejects_bad_geometry(kwargs, match):
    with pytest.raises(ValueError, match=match):
        ImageCdrWriter(**kwargs)


def test_writer_rejects_bad_stamp_and_image_shape():
    writer = ImageCdrWriter(2, 3, 'rgb8')
    with pytest.raises(ValueError, match='int32 sec'):
        writer.set_stamp(2**31, 0)
    with pytest.raises(ValueError, match='uint32'):
        writer.set_stamp(0, -1)
    with pytest.raises(ValueError, match=r'image shape \(3, 2, 3\)'):
        writer.serialize(0, 0, np.zeros((3, 2, 3), np.uint8))


# --- bad buffers: always ImageCdrError (a ValueError) that says what is wrong -------

def small_message(frame_id='cam'):
    return serialize_message(image_message(random_pixels((3, 2, 3), 'rgb8'), 'rgb8',
                                           frame_id=frame_id, pad=1))


def test_every_truncation_is_reported_as_truncated():
    buffer = small_message()
    for length in range(len(buffer)):
        with pytest.raises(ImageCdrError, match='truncated'):
            decode_image(buffer[:length])
    assert issubclass(ImageCdrError, ValueError)


@pytest.mark.parametrize('kind, name', [(b'\x00\x02', 'PL_CDR_BE'), (b'\x00\x07', 'CDR2_LE'),
                                        (b'\x12\x34', 'unknown')])
def test_unknown_encapsulation(kind, name):
    buffer = kind + small_message()[2:]
    with pytest.raises(ImageCdrError, match=f'encapsulation 0x{kind.hex()} \\({name}\\)'):
        decode_image(buffer)


def patch_u32(buffer, offset, value):
    out = bytearray(buffer)
    struct.pack_into('<I', out, offset, value)
    return bytes(out)


def layout():
    """Offsets of the small message's fields (frame_id 'cam': no padding before height)."""
    return dict(frame_len=12, height=20, width=24, enc_len=28, step=40, data_len=44)


def test_data_length_must_match_height_times_step():
    buffer, at = small_message(), layout()
    assert decode_image(buffer).step == 7  # the layout() offsets are right
    with pytest.raises(ImageCdrError, match=r'data length 21 B does not match height \* step '
                                            r'= 4 \* 7 = 28 B'):
        decode_image(patch_u32(buffer, at['height'], 4))
    with pytest.raises(ImageCdrError, match='truncated buffer: data'):
        decode_image(patch_u32(buffer, at['data_len'], 22))
    with pytest.raises(ImageCdrError, match='4 B after the end of the data'):
        decode_image(patch_u32(buffer, at['data_len'], 17))
    with pytest.raises(ImageCdrError, match=r'step 7 B is smaller than width \* channels \* '
                                            r'bytes = 3 \* 3 \* 1 = 9 B for rgb8'):
        decode_image(patch_u32(buffer, at['width'], 3))


def test_end_padding_of_up_to_three_bytes_is_accepted():
    buffer = small_message()
    for extra in (1, 2, 3):
        assert decode_image(buffer + bytes(extra)).height == 3
    with pytest.raises(ImageCdrError, match='after the end'):
        decode_image(buffer + bytes(4))


def test_string_errors_name_the_field():
    buffer, at = small_message(), layout()
    with pytest.raises(ImageCdrError, match=r'truncated buffer: header.frame_id \(4000000000 B'):
        decode_image(patch_u32(buffer, at['frame_len'], 4_000_000_000))
    bad = bytearray(buffer)
    bad[at['enc_len'] + 8] = ord('x')  # the NUL after 'rgb8'
    with pytest.raises(ImageCdrError, match='encoding is not NUL-terminated'):
        decode_image(bytes(bad))
    bad = bytearray(buffer)
    bad[at['frame_len'] + 4:at['frame_len'] + 8] = b'\xff\xfe\xfd\x00'  # was 'cam\0'
    with pytest.raises(ImageCdrError, match='header.frame_id is not UTF-8'):
        decode_image(bytes(bad))


def test_random_corruption_never_escapes_as_another_exception():
    """Seeded fuzzing: flipped bytes and cuts either decode or raise ImageCdrError."""
    rng = np.random.default_rng(5)
    original = np.frombuffer(small_message(LONG_FRAME_ID[:37]), np.uint8)
    outcomes = set()
    for _ in range(2000):
        corrupted = original.copy()
        at = rng.integers(0, corrupted.size, rng.integers(1, 4))
        corrupted[at] = rng.integers(0, 256, at.size)
        buffer = corrupted[:rng.integers(corrupted.size - 8, corrupted.size + 1)].tobytes()
        try:
            decode_image(buffer)
            outcomes.add('decoded')
        except ImageCdrError:
            outcomes.add('error')
    assert outcomes == {'decoded', 'error'}


# --- the field-by-field reference decode_image is checked against -----------------

class Reader:
    """Cursor over a CDR body with bounds checks that name the field being read."""

    def __init__(self, view: memoryview, order: str):
        self.view, self.pos = view, HEADER_SIZE
        self._u32 = struct.Struct(order + 'I')
        self._i32 = struct.Struct(order + 'i')

    def need(self, count: int, what: str) -> None:
        if self.pos + count > len(self.view):
            raise ImageCdrError(
                f'truncated buffer: {what} needs {count} B at offset {self.pos}, '
                f'the buffer has {len(self.view)} B')

    def uint32(self, what: str, signed: bool = False) -> int:
        self.pos += (HEADER_SIZE - self.pos) % 4  # aligned after the encapsulation header
        self.need(4, what)
        value = (self._i32 if signed else self._u32).unpack_from(self.view, self.pos)[0]
        self.pos += 4
        return value

    def uint8(self, what: str) -> int:
        self.need(1, what)
        value = self.view[self.pos]
        self.pos += 1
        return value

    def string(self, what: str) -> str:
        length = self.uint32(f'length of {what}')
        if length == 0:  # not what Fast CDR writes for '', but unambiguous
            return ''
        self.need(length, f'{what} ({length} B as its length says)')
        raw = self.view[self.pos:self.pos + length]
        if raw[-1] != 0:
            raise ImageCdrError(f'{what} is not NUL-terminated (length {length} B at offset '
                                f'{self.pos})')
        self.pos += length
        try:
            return bytes(raw[:-1]).decode('utf-8')
        except UnicodeDecodeError as exc:
            raise ImageCdrError(f'{what} is not UTF-8: {exc}') from None

    def sequence(self, what: str) -> memoryview:
        length = self.uint32(f'length of {what}')
        self.need(length, f'{what} ({length} B as its length says)')
        data = self.view[self.pos:self.pos + length]
        self.pos += length
        return data


def decode_careful(view: memoryview) -> CdrImage:
    """Read decode_image field by field with a cursor, naming the field a check failed on.

    The reference the package's decoder is checked against.
    """
    if len(view) < HEADER_SIZE:
        raise ImageCdrError(f'truncated buffer: {len(view)} B, not even the 4 B '
                            'encapsulation header')
    kind = bytes(view[:2])
    order = _ENCAPSULATIONS.get(kind)
    if order is None:
        name = _ENCAPSULATION_NAMES.get(kind, 'unknown')
        raise ImageCdrError(f'unsupported encapsulation 0x{kind.hex()} ({name}); expected '
                            '0x0000 (CDR big-endian) or 0x0001 (CDR little-endian)')
    cursor = Reader(view, order)
    stamp = Stamp(cursor.uint32('header.stamp.sec', signed=True),
                  cursor.uint32('header.stamp.nanosec'))
    frame_id = cursor.string('header.frame_id')
    height, width = cursor.uint32('height'), cursor.uint32('width')
    encoding = cursor.string('encoding')
    is_bigendian = cursor.uint8('is_bigendian')
    step = cursor.uint32('step')
    data = cursor.sequence('data')
    offset = cursor.pos - len(data)
    extra = len(view) - cursor.pos
    if extra > 3:
        raise ImageCdrError(f'{extra} B after the end of the data (at most 3 B of end '
                            'padding expected): not an Image, or lengths that disagree')
    if len(data) != height * step:
        raise ImageCdrError(f'data length {len(data)} B does not match height * step = '
                            f'{height} * {step} = {height * step} B')
    pixels = None
    if encoding in PIXEL_FORMATS:
        pixels = _pixel_view(view, offset, height, width, encoding, is_bigendian, step)
    return CdrImage(stamp, frame_id, height, width, encoding, is_bigendian, step, data, pixels)


def _same(fast, careful):
    assert fast.stamp == careful.stamp and fast.frame_id == careful.frame_id
    assert fast[2:7] == careful[2:7]   # height, width, encoding, is_bigendian, step
    assert bytes(fast.data) == bytes(careful.data)
    if careful.pixels is None:
        assert fast.pixels is None
        return
    assert fast.pixels.dtype == careful.pixels.dtype and fast.pixels.strides == \
        careful.pixels.strides
    assert_array_equal(fast.pixels, careful.pixels)


@pytest.mark.parametrize('encoding, size, pad', CASES)
def test_decode_image_reads_every_frame_rclpy_writes_as_the_careful_reader_does(encoding, size,
                                                                                pad):
    shape = size + (PIXEL_FORMATS[encoding][0],)
    msg = image_message(random_pixels(shape, encoding), encoding, pad=pad)
    for frame_id in ('', 'a', 'abcd', LONG_FRAME_ID):
        msg.header.frame_id = frame_id
        view = memoryview(serialize_message(msg)).cast('B')
        _same(decode_image(view), decode_careful(view))


def test_decode_image_answers_every_corrupted_frame_as_the_careful_reader_does():
    """Seeded corruption of a small frame: the same fields, or the same error, as the reference.

    The same fields where the careful reader decodes, the same error text where it
    refuses.
    """
    rng = np.random.default_rng(11)
    original = np.frombuffer(small_message(LONG_FRAME_ID[:37]), np.uint8)
    answered = refused = 0
    for _ in range(3000):
        corrupted = original.copy()
        at = rng.integers(0, corrupted.size, rng.integers(1, 4))
        corrupted[at] = rng.integers(0, 256, at.size)
        view = memoryview(corrupted[:rng.integers(corrupted.size - 8,
                                                  corrupted.size + 1)].tobytes()).cast('B')
        try:
            careful = decode_careful(view)
        except ImageCdrError as exc:
            with pytest.raises(ImageCdrError) as raised:
                decode_image(view)
            assert str(raised.value) == str(exc)
            refused += 1
            continue
        _same(decode_image(view), careful)
        answered += 1
    assert answered > 100 and refused > 100, (answered, refused)


@pytest.mark.parametrize('length', range(0, 60))
def test_every_cut_of_a_frame_is_refused_as_the_careful_reader_refuses_it(length):
    buffer = memoryview(small_message('')[:length]).cast('B')
    with pytest.raises(ImageCdrError) as careful:
        decode_careful(buffer)
    with pytest.raises(ImageCdrError) as raised:
        decode_image(buffer)
    assert str(raised.value) == str(careful.value)


def test_an_encoding_without_a_pixel_format_is_read_without_pixels():
    msg = image_message(random_pixels((2, 3, 3), 'rgb8'), 'rgb8', frame_id='cam')
    msg.encoding = '8UC3'
    view = memoryview(serialize_message(msg)).cast('B')
    decoded = decode_image(view)
    assert decoded.pixels is None and decoded.encoding == '8UC3' and decoded.height == 2
    _same(decoded, decode_careful(view))


def test_a_string_of_length_zero_is_empty():
    body = struct.pack('<iII', 1, 2, 0)                  # stamp, frame_id length 0 (no NUL)
    body += struct.pack('<III', 1, 1, 5) + b'mono8'      # height, width, encoding without NUL
    buffer = b'\x00\x01\x00\x00' + body
    good = buffer[:-1] + b'\x00'                         # 'mono' and its NUL
    good += b'\x00' + bytes((-(len(good) + 1)) % 4)      # is_bigendian, alignment
    good += struct.pack('<II', 1, 1) + b'\x07'           # step, data
    decoded = decode_image(good)
    assert decoded.frame_id == '' and decoded.encoding == 'mono' and decoded.pixels is None
    _same(decoded, decode_careful(memoryview(good)))
