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

"""sensor_msgs/msg/Image in its CDR serialization: read and write without rclpy messages.

A `raw=True` subscription delivers each frame as the `bytes` that the
middleware carried, and `Publisher.publish` accepts such `bytes` as well.
Going through those bytes directly saves the conversion between CDR and a
Python message each way (docs/BENCHMARKS.md, "image transport"): `decode_image`
reads the fields and returns the pixels as a numpy view into the buffer, and
`ImageCdrWriter` keeps one serialized frame whose stamp and pixels are
rewritten in place.

Layout (OMG CDR, XCDR version 1, as rmw_fastrtps_cpp writes it; checked
against rclpy.serialization in the tests):

    4 B   encapsulation: 0x00 0x00 big-endian CDR, 0x00 0x01 little-endian
          CDR, then two option bytes (0 here; XCDR puts the count of
          end padding bytes in their lowest two bits)
    then, each primitive aligned to its own size counted from the byte after
    the encapsulation header (alignment padding is unspecified content):
    int32 header.stamp.sec, uint32 header.stamp.nanosec
    string header.frame_id   uint32 length including the NUL, bytes, NUL
    uint32 height, uint32 width
    string encoding
    uint8 is_bigendian
    uint32 step
    sequence<uint8> data     uint32 length, bytes

The pixel bytes follow the frame's own byte-order flag `is_bigendian` (it
matters for 16-bit encodings only), independent of the CDR byte order.

No rclpy import: the node files pass the bytes in and out.
"""

import struct
from typing import NamedTuple, Optional

import numpy as np

#: Encapsulation identifiers (first two bytes) -> struct byte-order prefix.
_ENCAPSULATIONS = {b'\x00\x00': '>', b'\x00\x01': '<'}
_ENCAPSULATION_NAMES = {b'\x00\x02': 'PL_CDR_BE', b'\x00\x03': 'PL_CDR_LE',
                        b'\x00\x06': 'CDR2_BE', b'\x00\x07': 'CDR2_LE',
                        b'\x00\x08': 'D_CDR2_BE', b'\x00\x09': 'D_CDR2_LE',
                        b'\x00\x0a': 'PL_CDR2_BE', b'\x00\x0b': 'PL_CDR2_LE'}
HEADER_SIZE = 4  # encapsulation header; CDR alignment counts from its end

#: Encodings whose pixels the reader can shape: name -> (channels, bytes per channel).
#: Names as in sensor_msgs/image_encodings.hpp.
PIXEL_FORMATS = {
    'rgb8': (3, 1), 'bgr8': (3, 1), 'rgba8': (4, 1), 'bgra8': (4, 1), 'mono8': (1, 1),
    'rgb16': (3, 2), 'bgr16': (3, 2), 'rgba16': (4, 2), 'bgra16': (4, 2), 'mono16': (1, 2),
}


class ImageCdrError(ValueError):
    """The bytes are not a readable sensor_msgs/Image in CDR (the text says what is wrong)."""


class Stamp(NamedTuple):
    """header.stamp: seconds and nanoseconds (the fields of builtin_interfaces/Time)."""

    sec: int
    nanosec: int

    @property
    def nanoseconds(self) -> int:
        """The stamp in integer nanoseconds (for rclpy.time.Time(nanoseconds=...))."""
        return self.sec * 1_000_000_000 + self.nanosec


class CdrImage(NamedTuple):
    """The fields of one serialized Image; `data` and `pixels` are views into the buffer.

    `data`: memoryview of the height * step pixel bytes. `pixels`: (height,
    width, channels) numpy view honouring `step` (row padding), dtype uint8
    or uint16 in the byte order of `is_bigendian`; None when the encoding is
    not in PIXEL_FORMATS. Both are read-only when the buffer is `bytes` and
    stay valid only as long as the buffer is not modified.
    The attribute names match sensor_msgs/Image, so helpers that read
    `msg.height, msg.width, msg.encoding, msg.step, msg.is_bigendian,
    msg.data` accept a CdrImage as well.
    """

    stamp: Stamp
    frame_id: str
    height: int
    width: int
    encoding: str
    is_bigendian: int
    step: int
    data: memoryview
    pixels: Optional[np.ndarray]


#: (bytes per channel, big-endian flag) -> numpy dtype of one channel (made once, not per frame)
_DTYPES = {(1, False): np.dtype(np.uint8), (1, True): np.dtype(np.uint8),
           (2, False): np.dtype('<u2'), (2, True): np.dtype('>u2')}


def pixel_dtype(encoding: str, is_bigendian: int) -> Optional[np.dtype]:
    """Return the numpy dtype of a channel of `encoding` (None if unknown), byte order per flag."""
    fmt = PIXEL_FORMATS.get(encoding)
    return None if fmt is None else _DTYPES[fmt[1], bool(is_bigendian)]


def _pixel_view(buffer, offset, height, width, encoding, is_bigendian, step):
    channels, size = PIXEL_FORMATS[encoding]
    if step < width * channels * size:
        raise ImageCdrError(
            f'step {step} B is smaller than width * channels * bytes = {width} * {channels} '
            f'* {size} = {width * channels * size} B for {encoding}')
    # Rows `step` bytes apart: a strided view, no copy (numpy checks the bounds again).
    return np.ndarray((height, width, channels), dtype=pixel_dtype(encoding, is_bigendian),
                      buffer=buffer, offset=offset, strides=(step, channels * size, size))


#: CDR byte order -> (sec, nanosec, length of frame_id), (height, width, length of
#: encoding), (one uint32): the fields that lie together, each read in one unpack.
_STRUCTS = {order: (struct.Struct(order + 'iII'), struct.Struct(order + '3I'),
                    struct.Struct(order + 'I'))
            for order in _ENCAPSULATIONS.values()}


def _need(size: int, pos: int, count: int, what: str) -> None:
    if pos + count > size:
        raise ImageCdrError(f'truncated buffer: {what} needs {count} B at offset {pos}, '
                            f'the buffer has {size} B')


def _string(view: memoryview, pos: int, length: int, what: str):
    """(text, position after it) of a CDR string of `length` B (its NUL included) at pos."""
    if length == 0:  # not what Fast CDR writes for '', but unambiguous
        return '', pos
    end = pos + length
    if end > len(view):
        _need(len(view), pos, length, f'{what} ({length} B as its length says)')
    if view[end - 1] != 0:
        raise ImageCdrError(f'{what} is not NUL-terminated (length {length} B at offset '
                            f'{pos})')
    try:
        return bytes(view[pos:end - 1]).decode('utf-8'), end
    except UnicodeDecodeError as exc:
        raise ImageCdrError(f'{what} is not UTF-8: {exc}') from None


def decode_image(buffer) -> CdrImage:
    """Read a serialized sensor_msgs/Image (bytes, bytearray or memoryview) without copying it.

    Raises ImageCdrError, naming the field, for an unknown encapsulation, a
    truncated buffer, a string without its NUL or not UTF-8, data whose
    length is not height * step, a step too small for width and encoding, or
    bytes left over after the data beyond the end padding of at most 3 B that
    XCDR permits. `pixels` is None for an encoding not in PIXEL_FORMATS.
    Neighbouring fields are read in one unpack each: a frame meets cold
    caches, where every Python call counts (docs/latency.md).
    """
    view = memoryview(buffer).cast('B')
    size = len(view)
    if size < HEADER_SIZE:
        raise ImageCdrError(f'truncated buffer: {size} B, not even the 4 B '
                            'encapsulation header')
    kind = bytes(view[:2])
    order = _ENCAPSULATIONS.get(kind)
    if order is None:
        name = _ENCAPSULATION_NAMES.get(kind, 'unknown')
        raise ImageCdrError(f'unsupported encapsulation 0x{kind.hex()} ({name}); expected '
                            '0x0000 (CDR big-endian) or 0x0001 (CDR little-endian)')
    head, three, one = _STRUCTS[order]
    if size < 16:
        _need(size, 4, 4, 'header.stamp.sec')
        _need(size, 8, 4, 'header.stamp.nanosec')
        _need(size, 12, 4, 'length of header.frame_id')
    sec, nanosec, length = head.unpack_from(view, 4)
    frame_id, pos = _string(view, 16, length, 'header.frame_id')
    pos += (-pos) % 4   # HEADER_SIZE is a multiple of 4: align on the absolute offset
    if pos + 12 > size:
        _need(size, pos, 4, 'height')
        _need(size, pos + 4, 4, 'width')
        _need(size, pos + 8, 4, 'length of encoding')
    height, width, length = three.unpack_from(view, pos)
    encoding, pos = _string(view, pos + 12, length, 'encoding')
    _need(size, pos, 1, 'is_bigendian')
    is_bigendian = view[pos]
    pos += 1
    pos += (-pos) % 4
    if pos + 8 > size:
        _need(size, pos, 4, 'step')
        _need(size, pos + 4, 4, 'length of data')
    step = one.unpack_from(view, pos)[0]
    data_len = one.unpack_from(view, pos + 4)[0]
    offset = pos + 8
    _need(size, offset, data_len, f'data ({data_len} B as its length says)')
    extra = size - offset - data_len
    if extra > 3:
        raise ImageCdrError(f'{extra} B after the end of the data (at most 3 B of end '
                            'padding expected): not an Image, or lengths that disagree')
    if data_len != height * step:
        raise ImageCdrError(f'data length {data_len} B does not match height * step = '
                            f'{height} * {step} = {height * step} B')
    pixels = None
    if encoding in PIXEL_FORMATS:
        pixels = _pixel_view(view, offset, height, width, encoding, is_bigendian, step)
    return CdrImage(Stamp(sec, nanosec), frame_id, height, width, encoding, is_bigendian, step,
                    view[offset:offset + data_len], pixels)


class ImageCdrWriter:
    """One reusable little-endian CDR Image of fixed size, encoding, step and frame_id.

    Per frame only the stamp and the pixels change: write the pixels into
    `pixels` (a writable (height, width, channels) view of the outgoing
    buffer; a renderer can draw straight into it), call `set_stamp`, and
    publish `to_bytes()`. Row padding (step > width * channels * bytes) and
    alignment padding are zero and stay so.

        writer = ImageCdrWriter(480, 640, 'rgb8', frame_id='camera_optical_frame')
        np.copyto(writer.pixels, image)            # or render into writer.pixels
        writer.set_stamp(sec, nanosec)
        publisher.publish(writer.to_bytes())       # rclpy's publish takes bytes

    The byte layout equals rclpy's serialize_message of the same Image except
    in the alignment padding, which rclpy leaves unspecified.
    """

    def __init__(self, height: int, width: int, encoding: str, frame_id: str = '',
                 step: Optional[int] = None, is_bigendian: int = 0):
        for name, value in (('height', height), ('width', width)):
            if not isinstance(value, (int, np.integer)) or isinstance(value, bool) \
                    or not 0 < value < 2**31:
                raise ValueError(f'{name} must be a positive integer, got {value!r}')
        if encoding not in PIXEL_FORMATS:
            raise ValueError(f'unsupported encoding {encoding!r}; supported: '
                             f'{", ".join(PIXEL_FORMATS)}')
        if is_bigendian not in (0, 1):
            raise ValueError(f'is_bigendian must be 0 or 1, got {is_bigendian!r}')
        channels, size = PIXEL_FORMATS[encoding]
        row = int(width) * channels * size
        step = row if step is None else step
        if not isinstance(step, (int, np.integer)) or isinstance(step, bool) or step < row:
            raise ValueError(f'step must be an integer >= width * channels * bytes = {row} B '
                             f'for {width} px of {encoding}, got {step!r}')
        if int(height) * int(step) >= 2**32:
            raise ValueError(f'height * step = {height * step} B does not fit a CDR sequence')
        self.height, self.width, self.encoding = int(height), int(width), encoding
        self.step, self.is_bigendian, self.frame_id = int(step), int(is_bigendian), frame_id
        size_data = self.height * self.step
        head = bytearray(b'\x00\x01\x00\x00')  # little-endian CDR, no options

        def align(size):  # CDR alignment counts from the end of the encapsulation header
            head.extend(bytes((HEADER_SIZE - len(head)) % size))

        def string(text):
            raw = text.encode('utf-8')
            head.extend(struct.pack('<I', len(raw) + 1) + raw + b'\x00')

        head.extend(bytes(8))  # header.stamp: set_stamp
        string(frame_id)
        align(4)
        head.extend(struct.pack('<II', self.height, self.width))
        string(encoding)
        head.append(self.is_bigendian)
        align(4)
        head.extend(struct.pack('<II', self.step, size_data))
        #: Offset of the first pixel byte in `buffer`.
        self.data_offset = len(head)
        self._buffer = head + bytes(size_data)
        self._pixels = _pixel_view(self._buffer, self.data_offset, self.height, self.width,
                                   encoding, self.is_bigendian, self.step)

    @property
    def pixels(self) -> np.ndarray:
        """Writable (height, width, channels) view of the pixels inside the outgoing buffer."""
        return self._pixels

    @property
    def buffer(self) -> bytearray:
        """The whole serialized message (reused: changes with every frame written)."""
        return self._buffer

    def set_stamp(self, sec: int, nanosec: int) -> None:
        """Write header.stamp (sec: int32, nanosec: uint32, as builtin_interfaces/Time)."""
        try:
            struct.pack_into('<iI', self._buffer, HEADER_SIZE, sec, nanosec)
        except struct.error as exc:
            raise ValueError(f'stamp ({sec!r}, {nanosec!r}) does not fit int32 sec and uint32 '
                             f'nanosec: {exc}') from None

    def set_stamp_ns(self, nanoseconds: int) -> None:
        """Write header.stamp from integer nanoseconds (rclpy Time.nanoseconds)."""
        sec, nanosec = divmod(int(nanoseconds), 1_000_000_000)
        self.set_stamp(sec, nanosec)

    def to_bytes(self) -> bytes:
        """Return a bytes copy of the current frame: what rclpy's Publisher.publish accepts."""
        return bytes(self._buffer)

    def serialize(self, sec: int, nanosec: int, image=None) -> bytes:
        """Stamp, copy `image` (same shape as `pixels`) in if given, and return `to_bytes()`."""
        if image is not None:
            image = np.asarray(image)
            if image.shape != self._pixels.shape and image.shape != self._pixels.shape[:2]:
                raise ValueError(f'image shape {image.shape} does not match the writer\'s '
                                 f'{self._pixels.shape} ({self.encoding})')
            np.copyto(self._pixels, image.reshape(self._pixels.shape), casting='same_kind')
        self.set_stamp(sec, nanosec)
        return self.to_bytes()
