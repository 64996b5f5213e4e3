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

"""The camera node's capture loop as a pure object: open, retry, read, pace, count.

`CameraDriver.poll(now_s)` does at most one thing and says what happened
(an Event); `wait_s(now_s)` says how long the caller may sleep before the
next poll. The node runs `poll` in its capture thread and publishes the
frames; everything that decides (back-off after a failure, pacing of a
replay, skipping and counting bad frames, what a lost device means) lives
here and is tested without ROS or a camera.
"""

from dataclasses import dataclass
from typing import Callable, NamedTuple, Optional

import numpy as np

from actuator_ros_utils.param_spec import ParamSpec

from .backoff import Backoff, BackoffParameters, RatePacer
from .frame_source import EndOfStream, SourceError, SourceSpec, classify_source, fit_size


class Event(NamedTuple):
    """kind: 'frame' (image, stamp), 'skipped', 'opened', 'open_failed', 'lost', 'ended'.

    `message` says why for every kind but 'frame'; `retry_in_s` is the
    back-off delay after 'open_failed' and 'lost'.
    """

    kind: str
    image: Optional[np.ndarray] = None
    stamp: object = None
    message: str = ''
    retry_in_s: float = 0.0


@dataclass
class CameraCounters:
    """What the diagnostics report: frames published and skipped, (re)connections."""

    frames: int = 0
    skipped: int = 0
    opens: int = 0
    failed_opens: int = 0
    lost: int = 0
    last_problem: str = ''
    state: str = 'starting'


class CameraDriver:
    """Holds one frame source and decides when to open, read, wait or give up.

    source: a FrameSource (frame_source.py); rate_hz: the replay rate (a
    live device paces itself); width_px/height_px: output size (0 = as
    captured); stamp: returns the capture time put into the message.
    """

    def __init__(self, source, rate_hz: float, stamp: Callable[[], object],
                 width_px: int = 0, height_px: int = 0,
                 backoff: BackoffParameters = BackoffParameters()):
        self.source = source
        self.width_px, self.height_px = width_px, height_px
        self.counters = CameraCounters()
        self._stamp = stamp
        self._backoff = Backoff(backoff)
        self._pacer = RatePacer(rate_hz)
        self._open = False
        self._ended = False

    @property
    def ended(self) -> bool:
        return self._ended

    @property
    def is_open(self) -> bool:
        return self._open

    def wait_s(self, now_s: float) -> float:
        """How long nothing can happen (back-off, or the replay's next frame) [s]."""
        if self._ended:
            return float('inf')
        if not self._open:
            return self._backoff.remaining_s(now_s)
        if self.source.paced_by_source:
            return 0.0
        return self._pacer.wait_s(now_s)

    def poll(self, now_s: float) -> Optional[Event]:
        """Open if due, else read one frame if due; None when it is not time yet."""
        if self._ended:
            return None
        if not self._open:
            if not self._backoff.due(now_s):
                return None
            return self._try_open(now_s)
        if not self.source.paced_by_source:
            if self._pacer.wait_s(now_s) > 0.0:
                return None
            self._pacer.mark(now_s)
        return self._read(now_s)

    def _try_open(self, now_s: float) -> Event:
        try:
            self.source.open()
        except SourceError as exc:
            delay = self._backoff.failed(now_s)
            self.counters.failed_opens += 1
            self.counters.last_problem = str(exc)
            self.counters.state = 'waiting for the source'
            return Event('open_failed', message=str(exc), retry_in_s=delay)
        self._open = True
        self._pacer.reset()
        self.counters.opens += 1
        self.counters.state = 'capturing'
        return Event('opened', message=self.source.description)

    def _read(self, now_s: float) -> Event:
        try:
            capture = self.source.read(self._stamp)
        except SourceError as exc:
            self._open = False
            self.source.close()
            delay = self._backoff.failed(now_s)
            self.counters.lost += 1
            self.counters.last_problem = str(exc)
            self.counters.state = 'source lost'
            return Event('lost', message=str(exc), retry_in_s=delay)
        except EndOfStream as exc:
            self._open = False
            self._ended = True
            self.source.close()
            self.counters.state = 'replay ended'
            return Event('ended', message=str(exc))
        if capture.image is None:
            self.counters.skipped += 1
            self.counters.last_problem = capture.reason
            return Event('skipped', stamp=capture.stamp, message=capture.reason)
        self._backoff.succeeded()
        self.counters.frames += 1
        image = fit_size(capture.image, self.width_px, self.height_px)
        return Event('frame', image=image, stamp=capture.stamp)

    def close(self) -> None:
        if self._open:
            self.source.close()
            self._open = False


# --- parameters of the camera node (pure mapping; the node only declares them) -------------

@dataclass(frozen=True)
class CameraConfig:
    """The camera node's configuration, checked."""

    spec: SourceSpec
    width_px: int
    height_px: int
    frame_rate_hz: float
    loop: bool
    frame_id: str
    compressed: bool
    backoff: BackoffParameters


CAMERA_SPECS = (
    ParamSpec('device', '0', 'Camera index (0), V4L2 path (/dev/video0), video file or folder '
              'of images to replay', read_only=True),
    ParamSpec('width_px', 0, 'Image width asked of the camera; frames of another width are '
              'resized (0 = as captured)', 'px', 0, 8192, read_only=True),
    ParamSpec('height_px', 0, 'Image height asked of the camera; frames of another height are '
              'resized (0 = as captured)', 'px', 0, 8192, read_only=True),
    ParamSpec('frame_rate_hz', 10.0, 'Frame rate asked of the camera; the rate of a replay',
              'Hz', 0.1, 500.0, read_only=True),
    ParamSpec('frame_id', 'camera_optical_frame', 'header.frame_id of the images'),
    ParamSpec('loop', False, 'Replay a video file or folder again from the start at its end',
              read_only=True),
    ParamSpec('compressed', False, 'Also publish camera/image_raw/compressed (sensor_msgs/'
              'CompressedImage as image_transport\'s compressed plugin), while it has '
              'subscribers', read_only=True),
    ParamSpec('retry_initial_s', 0.5, 'First delay before reopening a missing or lost camera',
              's', 0.01, 60.0, read_only=True),
    ParamSpec('retry_max_s', 10.0, 'Longest delay between reopening attempts', 's', 0.01,
              600.0, read_only=True),
)


def build_camera_config(values: dict) -> CameraConfig:
    """CameraConfig from parameter values; ValueError with the reason (e.g. a missing file)."""
    return CameraConfig(
        spec=classify_source(values['device']), width_px=values['width_px'],
        height_px=values['height_px'], frame_rate_hz=values['frame_rate_hz'],
        loop=values['loop'], frame_id=values['frame_id'], compressed=values['compressed'],
        backoff=BackoffParameters(initial_s=values['retry_initial_s'],
                                  max_s=values['retry_max_s']))
