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

"""Where camera frames come from: a V4L2 device, a video file or a folder of images.

Pure (OpenCV and numpy, no rclpy). `classify_source(device)` turns the
camera node's `device` parameter into a SourceSpec; `make_source(spec, ...)`
builds the matching FrameSource. Every source has the same small interface:

- `open()`: acquire the device or file; raises SourceError with a reason
  a user can act on (the camera driver retries with back-off).
- `read(stamp)`: one Capture: the frame (HxWx3 uint8 BGR) and the time
  `stamp()` returned right after the capture, or `image=None` with the
  reason when a frame could not be decoded (skipped and counted by the
  caller). Raises SourceError when the device is lost (unplugged) and
  EndOfStream at the end of a replay that does not loop.
- `close()`, `description`, `paced_by_source` (a live camera blocks in
  read() until its next frame; a replay is paced by the caller).
"""

import os
import re
from dataclasses import dataclass
from typing import Callable, List, NamedTuple, Optional, Union

import cv2
import numpy as np

IMAGE_EXTENSIONS = ('.png', '.jpg', '.jpeg', '.bmp', '.tif', '.tiff', '.ppm', '.pgm', '.webp')
#: Consecutive failed grabs after which a live device counts as lost.
MAX_FAILED_GRABS = 5
#: Consecutive undecodable frames of a video file after which it counts as ended.
MAX_FAILED_DECODES = 50


class SourceError(RuntimeError):
    """The frame source cannot be opened or was lost; retry later."""


class EndOfStream(Exception):
    """A replay that does not loop has no more frames."""


class Capture(NamedTuple):
    """One read: image (HxWx3 uint8 BGR) or None, the capture stamp, and why it is None."""

    image: Optional[np.ndarray]
    stamp: object
    reason: str = ''


@dataclass(frozen=True)
class SourceSpec:
    """kind: 'device' (index or /dev path), 'video' (a file) or 'folder' (image files)."""

    kind: str
    target: Union[int, str]

    @property
    def live(self) -> bool:
        return self.kind == 'device'


def classify_source(device: str) -> SourceSpec:
    """SourceSpec of the camera node's `device` parameter.

    '0', '1', ...: V4L2 device index; '/dev/...': device path (may appear
    later: it is retried); a directory: folder of images; an image file: a
    folder of that one image; any other existing file: a video. A path that
    does not exist (outside /dev) raises ValueError: a typo should stop the
    node at start-up, not be retried for ever.
    """
    text = str(device).strip()
    if not text:
        raise ValueError('device must name a camera index, a /dev/video* path, a video file '
                         'or a folder of images; got an empty string')
    if re.fullmatch(r'\d+', text):
        return SourceSpec('device', int(text))
    path = os.path.expanduser(text)
    if path.startswith('/dev/'):
        return SourceSpec('device', path)
    if os.path.isdir(path):
        return SourceSpec('folder', path)
    if os.path.isfile(path):
        if path.lower().endswith(IMAGE_EXTENSIONS):
            return SourceSpec('folder', path)
        return SourceSpec('video', path)
    raise ValueError(f'device {text!r}: no such file or folder (a camera is an index such as '
                     '0 or a /dev/video* path)')


def v4l2_index(target: Union[int, str]) -> Union[int, str]:
    """Return the index of /dev/videoN (also through /dev/v4l/by-id links), else `target`.

    OpenCV's V4L2 backend opens every build's devices by index; by path only
    in some builds.
    """
    if isinstance(target, int):
        return target
    match = re.fullmatch(r'/dev/video(\d+)', os.path.realpath(target))
    return int(match.group(1)) if match else target


def natural_key(name: str):
    """Sort key that orders frame_2.png before frame_10.png."""
    return [int(part) if part.isdigit() else part.lower() for part in re.split(r'(\d+)', name)]


def list_images(path: str) -> List[str]:
    """Image files of a folder in natural order (or [path] for a single image file)."""
    if os.path.isfile(path):
        return [path]
    names = [n for n in os.listdir(path) if n.lower().endswith(IMAGE_EXTENSIONS)
             and os.path.isfile(os.path.join(path, n))]
    return [os.path.join(path, n) for n in sorted(names, key=natural_key)]


def to_bgr8(image) -> np.ndarray:
    """HxWx3 uint8 BGR from what OpenCV decoded (grey, BGRA, BGR); ValueError otherwise."""
    if image is None or not isinstance(image, np.ndarray) or image.size == 0:
        raise ValueError('empty frame')
    if image.dtype != np.uint8:
        raise ValueError(f'frame of {image.dtype} pixels; only 8-bit images are published')
    if image.ndim == 2:
        return cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
    if image.ndim == 3 and image.shape[2] == 3:
        return image
    if image.ndim == 3 and image.shape[2] == 4:
        return cv2.cvtColor(image, cv2.COLOR_BGRA2BGR)
    if image.ndim == 3 and image.shape[2] == 1:
        return cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
    raise ValueError(f'frame of shape {image.shape}; expected grey, BGR or BGRA')


def fit_size(image: np.ndarray, width_px: int, height_px: int) -> np.ndarray:
    """`image` resized to width_px x height_px (0 keeps that dimension as it is)."""
    h, w = image.shape[:2]
    target = (width_px or w, height_px or h)
    if target == (w, h):
        return image
    shrink = target[0] * target[1] < w * h
    return cv2.resize(image, target, interpolation=cv2.INTER_AREA if shrink else cv2.INTER_LINEAR)


class FolderSource:
    """Image files of a folder in natural order, read with cv2.imread, optionally looped."""

    paced_by_source = False

    def __init__(self, path: str, loop: bool = False):
        self.path = path
        self.loop = loop
        self._files: List[str] = []
        self._index = 0
        self._decoded_this_pass = 0

    @property
    def description(self) -> str:
        return f'{len(self._files)} image(s) in {self.path}'

    def open(self) -> None:
        if not os.path.exists(self.path):
            raise SourceError(f'{self.path} does not exist')
        self._files = list_images(self.path)
        if not self._files:
            raise SourceError(f'no image files ({", ".join(IMAGE_EXTENSIONS)}) in {self.path}')
        self._index = 0
        self._decoded_this_pass = 0

    def read(self, stamp: Callable[[], object]) -> Capture:
        if self._index >= len(self._files):
            if not self.loop:
                raise EndOfStream(f'all {len(self._files)} images of {self.path} played')
            if self._decoded_this_pass == 0:
                raise EndOfStream(f'no image of {self.path} can be decoded')
            self._index = 0
            self._decoded_this_pass = 0
        name = self._files[self._index]
        self._index += 1
        image = cv2.imread(name, cv2.IMREAD_UNCHANGED)
        now = stamp()
        try:
            image = to_bgr8(image)
        except ValueError as exc:
            return Capture(None, now, f'cannot decode {os.path.basename(name)}: {exc}')
        self._decoded_this_pass += 1
        return Capture(image, now)

    def close(self) -> None:
        self._files = []


class CaptureSource:
    """cv2.VideoCapture on a V4L2 device (index or path) or on a video file.

    Devices are asked for width x height at fps (0 = leave as is) with a
    one-frame driver buffer, so that a frame is as fresh as possible; a
    device that fails MAX_FAILED_GRABS grabs in a row counts as lost. A
    video file's frames that fail to decode are skipped; at its end it is
    reopened when looping, otherwise EndOfStream.
    """

    def __init__(self, spec: SourceSpec, width_px: int = 0, height_px: int = 0,
                 fps: float = 0.0, loop: bool = False, capture_factory=cv2.VideoCapture):
        if spec.kind not in ('device', 'video'):
            raise ValueError(f'CaptureSource reads devices and video files, not {spec.kind!r}')
        self.spec = spec
        self.width_px, self.height_px, self.fps, self.loop = width_px, height_px, fps, loop
        self._factory = capture_factory
        self._cap = None
        self._failed = 0
        self._decoded_this_pass = 0

    @property
    def paced_by_source(self) -> bool:
        return self.spec.live

    @property
    def description(self) -> str:
        if self.spec.live:
            return f'camera {self.spec.target} (V4L2)'
        return f'video {self.spec.target}'

    def _open_capture(self):
        if self.spec.live:
            return self._factory(v4l2_index(self.spec.target), cv2.CAP_V4L2)
        return self._factory(self.spec.target)

    def open(self) -> None:
        self.close()
        cap = self._open_capture()
        if cap is None or not cap.isOpened():
            if cap is not None:
                cap.release()
            if self.spec.live:
                target = self.spec.target
                path = f'/dev/video{target}' if isinstance(target, int) else target
                raise SourceError(f'cannot open camera {target}: is it plugged in, and is '
                                  f'{path} readable by this user (group video)?')
            raise SourceError(f'cannot open video {self.spec.target}: not a video OpenCV '
                              'can decode')
        if self.spec.live:
            cap.set(cv2.CAP_PROP_BUFFERSIZE, 1)
            if self.width_px:
                cap.set(cv2.CAP_PROP_FRAME_WIDTH, self.width_px)
            if self.height_px:
                cap.set(cv2.CAP_PROP_FRAME_HEIGHT, self.height_px)
            if self.fps:
                cap.set(cv2.CAP_PROP_FPS, self.fps)
        self._cap = cap
        self._failed = 0
        self._decoded_this_pass = 0

    def read(self, stamp: Callable[[], object]) -> Capture:
        if self._cap is None:
            raise SourceError(f'{self.description} is not open')
        if self.spec.live:
            return self._read_device(stamp)
        return self._read_video(stamp)

    def _read_device(self, stamp) -> Capture:
        grabbed = self._cap.grab()
        now = stamp()  # the frame's time: right after the driver handed it over
        if not grabbed:
            self._failed += 1
            if self._failed >= MAX_FAILED_GRABS:
                self.close()
                raise SourceError(f'{self.description} delivered no frame {MAX_FAILED_GRABS} '
                                  'times in a row (unplugged?)')
            return Capture(None, now, 'the device returned no frame')
        self._failed = 0
        ok, image = self._cap.retrieve()
        if not ok:
            return Capture(None, now, 'the frame could not be decoded')
        try:
            return Capture(to_bgr8(image), now)
        except ValueError as exc:
            return Capture(None, now, str(exc))

    def _read_video(self, stamp) -> Capture:
        ok, image = self._cap.read()
        now = stamp()
        if ok:
            try:
                image = to_bgr8(image)
            except ValueError as exc:
                return Capture(None, now, str(exc))
            self._failed = 0
            self._decoded_this_pass += 1
            return Capture(image, now)
        position = self._cap.get(cv2.CAP_PROP_POS_FRAMES)
        count = self._cap.get(cv2.CAP_PROP_FRAME_COUNT)
        self._failed += 1
        if 0 < position < count - 1 and self._failed < MAX_FAILED_DECODES:
            return Capture(None, now, f'frame {int(position)} could not be decoded')
        if not self.loop:
            raise EndOfStream(f'end of {self.spec.target}')
        if self._decoded_this_pass == 0:
            raise EndOfStream(f'no frame of {self.spec.target} can be decoded')
        self.open()  # reopening is the one rewind every backend supports
        return self._read_video(stamp)

    def close(self) -> None:
        if self._cap is not None:
            self._cap.release()
            self._cap = None


def make_source(spec: SourceSpec, width_px: int = 0, height_px: int = 0, fps: float = 0.0,
                loop: bool = False):
    """Open the FrameSource for `spec` (see the module docstring)."""
    if spec.kind == 'folder':
        return FolderSource(spec.target, loop)
    return CaptureSource(spec, width_px, height_px, fps, loop)
