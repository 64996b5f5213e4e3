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

"""Compressed bags as rosbag2 writes them (rosbag2_compression + its zstd plugin; no rclpy).

`ros2 bag record --compression-mode message|file --compression-format zstd`
writes one of two layouts (rosbag2 `jazzy`, sequential_compression_writer.cpp,
zstd_compressor.cpp):

- **message**: every message's serialized data is one zstd frame (level 1,
  content size in the frame header) inside an ordinary storage file; the
  storage file's topics, schemas and timestamps are as without compression.
- **file**: each storage file is written uncompressed, then, once finished,
  compressed whole into one zstd stream `<name>.<ext>.zstd` and the original
  removed. `relative_file_paths` lists the `.zstd` names; the per-file
  `files[].path` keeps the storage file's own name.

metadata.yaml says `compression_format: zstd` and `compression_mode: MESSAGE`
or `FILE` (upper case as rosbag2 writes it; rosbags writes lower case; both
are read), empty strings without compression.

Reading never writes next to a bag: a file-compressed storage file is
decompressed into a private temporary directory (`Scratch`, under $TMPDIR)
that is removed when the reader closes. zstd frames written here also carry
a content checksum (rosbag2 reads it; rosbag2 itself writes none), so a
flipped byte is caught instead of decoding into wrong data.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import weakref
from dataclasses import dataclass
from pathlib import Path

from actuator_bags.bag_format import (FILE_FLOOR_BYTES, FILE_MAX_BYTES, MAX_RATIO,
                                      MESSAGE_FLOOR_BYTES, MESSAGE_MAX_BYTES, BagError,
                                      output_limit, storage_of)
from actuator_bags.storage import open_storage

#: what `ros2 bag record --compression-mode` accepts (rosbag2 stores them upper case).
MODES = ('none', 'file', 'message')
#: compression formats rosbag2 ships a plugin for (rosbag2_compression_zstd).
FORMATS = ('zstd',)
#: rosbag2_compression_zstd's kDefaultZstdCompressionLevel.
ZSTD_LEVEL = 1
#: the first four bytes of every zstd frame (RFC 8878, section 3.1.1).
ZSTD_MAGIC = b'\x28\xb5\x2f\xfd'
_CHUNK_BYTES = 1 << 20
#: input fed to the decompressor at a time: a zstd RLE block turns 4 bytes into 128 KiB,
#: so 2 KiB give at most 64 MiB of output per call, checked against the limits below.
_FEED_BYTES = 2048
def _bomb(what: str, input_bytes: int, output_bytes: int, limit: int) -> BagError:
    from actuator_bags.bag_format import RefusedBag
    return RefusedBag(f'{what}: {input_bytes} compressed bytes would decompress to '
                      f'{"more than " if output_bytes > limit else ""}{output_bytes} bytes, '
                      f'over the limit of {limit} bytes (at most {MAX_RATIO}:1 beyond a floor); '
                      'refused (a decompression bomb?)')


class CorruptData(ValueError):
    """Compressed bytes that do not decompress (cut off, flipped, not zstd)."""


@dataclass(frozen=True)
class Compression:
    """How a bag is compressed: `mode` one of MODES, `format` one of FORMATS ('' for none)."""

    mode: str = 'none'
    format: str = ''

    def __post_init__(self):
        if self.mode not in MODES:
            raise BagError(f"unknown compression mode '{self.mode}': use one of "
                           f'{", ".join(MODES)}')
        if self.mode != 'none' and self.format not in FORMATS:
            raise BagError(f"compression format '{self.format}' is not supported (rosbag2 "
                           f'writes {", ".join(FORMATS)})')

    @property
    def compressed(self) -> bool:
        return self.mode != 'none'

    @property
    def per_message(self) -> bool:
        return self.mode == 'message'

    @property
    def per_file(self) -> bool:
        return self.mode == 'file'

    @property
    def suffix(self) -> str:
        """The extension a file-compressed storage file gets ('.zstd')."""
        return f'.{self.format}' if self.per_file else ''

    def metadata_fields(self) -> dict:
        """`compression_format` and `compression_mode` as rosbag2 writes them."""
        return {'compression_format': self.format if self.compressed else '',
                'compression_mode': self.mode.upper() if self.compressed else ''}

    def describe(self) -> str:
        return f'{self.format}, {self.mode} mode' if self.compressed else 'none'


NONE = Compression()


def compression_of(mode: str, fmt: str, where) -> Compression:
    """Return the Compression a metadata.yaml names (any case; '' and 'none' mean none).

    BagError naming `where` for a mode or format this reader does not know.
    """
    mode = (mode or '').strip().lower() or 'none'
    if mode == 'none':
        return NONE
    fmt = (fmt or '').strip().lower()
    if mode not in MODES:
        raise BagError(f"{where}: unknown compression_mode '{mode}' (rosbag2 writes none, "
                       'file or message)')
    if fmt not in FORMATS:
        raise BagError(f"{where}: compression format '{fmt}' is not supported (only "
                       f'{", ".join(FORMATS)}, which rosbag2 writes); decompress the bag with '
                       'a tool that knows it')
    return Compression(mode, fmt)


# -- names -------------------------------------------------------------------------------------
def split_compressed_name(name) -> tuple:
    """Split a file name into (storage file name, compression format or '').

    `a_0.mcap.zstd` -> ('a_0.mcap', 'zstd'), `a_0.db3` -> ('a_0.db3', '').
    """
    name = Path(name).name
    for fmt in FORMATS:
        if name.endswith('.' + fmt) and storage_of(name[:-len(fmt) - 1]):
            return name[:-len(fmt) - 1], fmt
    return name, ''


def bag_storage_of(path) -> str | None:
    """Storage id of a storage file, compressed whole or not ('mcap', 'sqlite3'), else None."""
    return storage_of(split_compressed_name(path)[0])


# -- payloads ----------------------------------------------------------------------------------
def _zstandard():
    import zstandard
    return zstandard


def looks_compressed(data) -> bool:
    """Tell whether the bytes start like a zstd frame (a CDR payload starts with 0x00)."""
    return bytes(data[:4]) == ZSTD_MAGIC


class MessageCodec:
    """Compresses and decompresses message payloads (one zstd frame each); one per thread."""

    def __init__(self, fmt: str = 'zstd'):
        if fmt not in FORMATS:
            raise BagError(f"compression format '{fmt}' is not supported")
        zstd = _zstandard()
        self._error = zstd.ZstdError
        self._compressor = zstd.ZstdCompressor(level=ZSTD_LEVEL, write_checksum=True)
        self._decompressor = zstd.ZstdDecompressor()

    def compress(self, data) -> bytes:
        return self._compressor.compress(bytes(data))

    def decompress(self, data, what='a message') -> bytes:
        """Return the payload of one frame.

        CorruptData (one line) if it is not an intact frame, RefusedBag if it would
        decompress past output_limit (the content size its header claims, or what
        streaming it gives).
        """
        data = bytes(data)
        if not looks_compressed(data):
            raise CorruptData('not a zstd frame (no zstd magic number)')
        limit = output_limit(len(data), MESSAGE_FLOOR_BYTES, MESSAGE_MAX_BYTES)
        try:
            size = _zstandard().frame_content_size(data)
        except self._error as exc:
            raise CorruptData(f'zstd: {exc}') from None
        if size > limit:
            raise _bomb(what, len(data), size, limit)
        if size >= 0:
            try:
                return self._decompressor.decompress(data)
            except self._error as exc:
                raise CorruptData(f'zstd: {exc}') from None
        # A frame without its content size in the header (not what rosbag2 writes): stream
        # it, a little input at a time, counting the output.
        stream, out, written = self._decompressor.decompressobj(), [], 0
        try:
            for i in range(0, len(data), _FEED_BYTES):
                out.append(stream.decompress(data[i:i + _FEED_BYTES]))
                written += len(out[-1])
                if written > limit:
                    raise _bomb(what, len(data), written, limit)
                if stream.eof:
                    break
        except self._error as exc:
            raise CorruptData(f'zstd: {exc}') from None
        if not stream.eof:
            raise CorruptData('zstd: frame is cut off')
        return b''.join(out)


class PayloadCheck:
    """Count the message payloads that are zstd frames, and find those that do not decompress.

    This tells a message-compressed bag without metadata, and is what `repair` reports.
    """

    def __init__(self):
        self.total = self.framed = 0
        self.corrupt = []          # (topic, stamp, reason), the first few
        self.corrupt_count = 0
        self._codec = None

    def add(self, topic, stamp, data) -> None:
        self.total += 1
        if not looks_compressed(data):
            return
        self.framed += 1
        self._codec = self._codec or MessageCodec()
        try:
            self._codec.decompress(data)
        except CorruptData as exc:
            self.corrupt_count += 1
            if len(self.corrupt) < 3:
                self.corrupt.append((topic, stamp, str(exc)))

    def note(self, message_mode: bool) -> str:
        """Return what is wrong with the payloads of a file of a message-compressed bag.

        '' if all decompress.
        """
        if not message_mode:
            return ''
        plain = self.total - self.framed
        parts = []
        if self.corrupt_count:
            topic, stamp, why = self.corrupt[0]
            parts.append(f'{self.corrupt_count} compressed message(s) do not decompress '
                         f'(the first on {topic} at {stamp} ns: {why})')
        if plain:
            parts.append(f'{plain} message(s) are not zstd frames')
        return '; '.join(parts)


# -- whole files -------------------------------------------------------------------------------
def compress_stream(fin, fout, size: int) -> int:
    """Compress the `size` bytes of `fin` into `fout`; return the bytes written.

    One zstd frame with content size, as rosbag2's compress_uri writes, plus a checksum.
    """
    compressor = _zstandard().ZstdCompressor(level=ZSTD_LEVEL, write_checksum=True)
    return compressor.copy_stream(fin, fout, size=size, read_size=_CHUNK_BYTES,
                                  write_size=_CHUNK_BYTES)[1]


def compress_file(src, dst) -> int:
    """Compress `src` into a new file `dst` (created exclusively); return the bytes written."""
    src, dst = Path(src), Path(dst)
    with src.open('rb') as fin, dst.open('xb') as fout:
        written = compress_stream(fin, fout, src.stat().st_size)
        fout.flush()
        os.fsync(fout.fileno())
    return written


def decompress_file(src, dst) -> int:
    """Decompress the zstd file `src` (one or more frames) into a new file `dst`.

    Return the bytes written. CorruptData if `src` is damaged or cut off, after writing to
    `dst` everything that decompressed before the damage (`repair` salvages from it);
    RefusedBag if the output would pass output_limit (`dst` then holds what came before).
    """
    from actuator_bags.bag_format import open_inside
    zstd = _zstandard()
    decompressor = zstd.ZstdDecompressor()
    written = 0
    with open_inside(src) as fin, Path(dst).open('xb') as fout:
        limit = output_limit(os.fstat(fin.fileno()).st_size, FILE_FLOOR_BYTES, FILE_MAX_BYTES)
        stream, in_frame = decompressor.decompressobj(), False
        while True:
            chunk = fin.read(_FEED_BYTES)
            if not chunk:
                break
            while chunk:
                in_frame = True
                try:
                    out = stream.decompress(chunk)
                except zstd.ZstdError as exc:
                    raise CorruptData(f'zstd: {exc} (after {written} decompressed bytes)') \
                        from None
                written += len(out)
                if written > limit:
                    raise _bomb(str(src), os.fstat(fin.fileno()).st_size, written, limit)
                fout.write(out)
                if stream.eof:            # a frame ended: what follows is the next frame
                    chunk, in_frame = stream.unused_data, False
                    stream = decompressor.decompressobj()
                else:
                    chunk = b''
    if in_frame:
        raise CorruptData(f'zstd: cut off (stream ends inside a frame, after {written} '
                          'decompressed bytes)')
    if written == 0:
        raise CorruptData('zstd: no data')
    return written


class Scratch:
    """Hold a private temporary directory for decompressed storage files.

    It lies under $TMPDIR, never beside a bag, and is removed by close(), at the latest
    when the object is collected.
    """

    def __init__(self):
        self._dir = None
        self._finalizer = None

    @property
    def path(self) -> Path:
        if self._dir is None:
            try:
                self._dir = Path(tempfile.mkdtemp(prefix='actuator_bags-'))
            except OSError as exc:
                raise BagError(f'cannot create a temporary directory for decompressed files '
                               f'({exc.strerror or exc}; set TMPDIR)') from exc
            self._finalizer = weakref.finalize(self, shutil.rmtree, str(self._dir), True)
        return self._dir

    def decompress(self, path, label=None) -> Path:
        """Decompress a file-compressed storage file here; return the decompressed copy.

        BagError (one line, naming `label` or the file) if it is damaged or the disk is
        full; the partial output is removed then.
        """
        path = Path(path)
        name, _fmt = split_compressed_name(path)
        target = self.path / name
        n = 1
        while target.exists():             # two bags' files of the same name
            target = self.path / f'{n}' / name
            target.parent.mkdir(exist_ok=True)
            n += 1
        try:
            decompress_file(path, target)
        except CorruptData as exc:
            target.unlink(missing_ok=True)
            raise BagError(f'{label or path}: damaged compressed file ({exc})') from None
        except BagError:
            target.unlink(missing_ok=True)
            raise
        except OSError as exc:
            target.unlink(missing_ok=True)
            raise BagError(f'{label or path}: cannot decompress it into {self.path} '
                           f'({exc.strerror or exc}; set TMPDIR to a disk with room for the '
                           'uncompressed file)') from exc
        return target

    def close(self) -> None:
        if self._finalizer is not None:
            self._finalizer()
        self._dir = self._finalizer = None


def open_bag_file(path, scratch: Scratch):
    """Open a read-only storage reader for one file a bag lists.

    A file compressed whole (`.zstd`) is decompressed into `scratch` first; errors name the
    file of the bag.
    """
    path = Path(path)
    if split_compressed_name(path)[1]:
        copy = scratch.decompress(path, label=path)
        try:
            return open_storage(copy, label=path)
        except BagError:
            copy.unlink(missing_ok=True)
            raise
    return open_storage(path)
