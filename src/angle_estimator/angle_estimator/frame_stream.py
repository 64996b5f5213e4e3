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

"""What the estimator node does with each frame, without rclpy: read, measure, count.

`FrameStream` holds the AngleEstimator (composition) and everything the
node reports about its input:

- per frame: read the message (a serialized sensor_msgs/Image straight from
  its CDR bytes, `image_cdr.decode_image`, a zero-copy view; or a
  CompressedImage's format and data, `compressed_image.decode`), measure it
  with the header stamp, and return a `Measurement` (angle, the joint
  velocity from the previous measured frame, the stamp) or the reason the
  frame was rejected. A frame that cannot be read is passed to
  `AngleEstimator.reject` (counted as kind 'image', tracking reset);
- frames lost on the way (gaps in the header stamps, `SamplePeriodEstimator`):
  `loss_warning()` returns one warning the first time frames are lost (a
  graph run without the Fast DDS profile shows up here);
- `diagnostics(now_s)`: (level, message, {key: value}) for /diagnostics,
  with the rates and counts since the previous report.

Times: `receive_s` is a monotonic receive time [s] (the node passes
time.monotonic()); stamps are integer nanoseconds of the message header, 0
(or negative) meaning unknown.
"""

import math
from typing import Callable, Dict, NamedTuple, Optional

import numpy as np

from actuator_ros_utils.compressed_image import CompressedImageError, decode
from actuator_ros_utils.image_cdr import ImageCdrError, decode_image
from actuator_ros_utils.sample_period import SamplePeriodEstimator

from .estimator import REJECTION_KINDS, AngleEstimator, Estimate, EstimationError, FrameStats
from .image_conversion import ColourView, ImageFormatError, cdr_view, image_view
from .parameters import EstimatorParameters

#: errors of a message that cannot be read as an image (counted as kind 'image')
READ_ERRORS = (ImageFormatError, ImageCdrError, CompressedImageError)
_NS = 1_000_000_000


class Measurement(NamedTuple):
    """One measured frame: angle [rad], velocity [rad/s] (None: unknown), stamp [ns] (0: none)."""

    angle_rad: float
    velocity_rad_s: Optional[float]
    stamp_ns: int
    estimate: Estimate


class Rejection(NamedTuple):
    """A frame that gave no angle: the reason and its kind (REJECTION_KINDS)."""

    reason: str
    kind: str


def compressed_view(format_text: str, data) -> ColourView:
    """Zero-copy ColourView of a decompressed CompressedImage payload (errors: READ_ERRORS)."""
    pixels, encoding = decode(data, format_text)
    height, width, channels = pixels.shape
    pixels = np.ascontiguousarray(pixels)  # imdecode's output already is: no copy
    return image_view(height, width, encoding, width * channels, 0, pixels)


class FrameStream:
    """Frames in, measurements out; counts what was received, measured, rejected and lost."""

    def __init__(self, params: Optional[EstimatorParameters] = None, period_window: int = 16):
        self._estimator = AngleEstimator(params)
        self._retired = FrameStats(0, 0, {kind: 0 for kind in REJECTION_KINDS}, '')
        self._period = SamplePeriodEstimator(window=period_window)
        self.received = 0
        self._last = None          # (time [s], from the stamp?, angle [rad]) of the last angle
        self._last_receive_s = None
        self._loss_warned = False
        self._report = None        # counts at the previous diagnostics report

    # ---- the estimator ---------------------------------------------------------------
    @property
    def estimator(self) -> AngleEstimator:
        return self._estimator

    @property
    def params(self) -> EstimatorParameters:
        return self._estimator.params

    def set_parameters(self, params: EstimatorParameters) -> None:
        """Build a new AngleEstimator for new parameters; the counts so far are kept."""
        self._retired = self.stats
        self._estimator = AngleEstimator(params)

    @property
    def stats(self) -> FrameStats:
        """Frames measured and rejected (by kind) since the stream was made."""
        now, old = self._estimator.stats, self._retired
        kinds = {k: old.rejected_by_kind[k] + now.rejected_by_kind[k] for k in REJECTION_KINDS}
        return FrameStats(old.measured + now.measured, old.rejected + now.rejected, kinds,
                          now.last_rejection or old.last_rejection)

    @property
    def lost(self) -> int:
        """Frames missing in the gaps of the header stamps so far."""
        return self._period.lost

    @property
    def stamp_period(self) -> SamplePeriodEstimator:
        return self._period

    # ---- per frame ---------------------------------------------------------------------
    def process_raw(self, buffer, receive_s: float):
        """Estimate from a serialized sensor_msgs/Image (raw bytes): Measurement or Rejection."""
        try:
            msg = decode_image(buffer)
        except ImageCdrError as exc:
            return self._frame(0, None, receive_s, str(exc))
        return self._frame(msg.stamp.nanoseconds, lambda: cdr_view(msg), receive_s)

    def process_compressed(self, format_text: str, data, stamp_ns: int, receive_s: float):
        """Return a sensor_msgs/CompressedImage's format, data and header stamp [ns]."""
        return self._frame(stamp_ns, lambda: compressed_view(format_text, data), receive_s)

    def _frame(self, stamp_ns: int, read: Optional[Callable[[], ColourView]], receive_s: float,
               unreadable: str = ''):
        self.received += 1
        self._last_receive_s = receive_s
        stamp_s = stamp_ns / _NS if stamp_ns > 0 else None
        if stamp_s is not None:
            self._period.add(stamp_s)
        if read is None:
            return self._reject(unreadable)
        try:
            view = read()
        except READ_ERRORS as exc:
            return self._reject(str(exc))
        except Exception as exc:  # noqa: BLE001 -- a bad frame must never stop the stream
            return self._reject(f'unexpected {type(exc).__name__}: {exc}', 'internal')
        try:
            estimate = self._estimator.estimate_view(view, stamp_s)
        except EstimationError as exc:  # counted by the estimator, tracking reset
            return Rejection(str(exc), exc.kind)
        time_s, stamped = (stamp_s, True) if stamp_s is not None else (receive_s, False)
        velocity = None
        if self._last is not None:
            last_s, last_stamped, last_angle = self._last
            if last_stamped == stamped and time_s > last_s:
                velocity = (estimate.angle_rad - last_angle) / (time_s - last_s)
        self._last = (time_s, stamped, estimate.angle_rad)
        return Measurement(estimate.angle_rad, velocity, max(stamp_ns, 0), estimate)

    def _reject(self, reason: str, kind: str = 'image') -> Rejection:
        self._estimator.reject(reason, kind)
        return Rejection(reason, kind)

    # ---- what the node reports ---------------------------------------------------------------
    def loss_warning(self) -> Optional[str]:
        """Return a warning the first time frames are lost (None otherwise, and ever after)."""
        if self._loss_warned or self._period.lost == 0:
            return None
        self._loss_warned = True
        period = self._period.period_s
        return (f'{self._period.lost} frame(s) lost before reaching the estimator (gaps in '
                f'the image stamps at {1.0 / period:.3g} Hz); counted in /diagnostics from '
                'now on. On one host run with the shipped Fast DDS profile (source '
                'scripts/env.sh, or FASTRTPS_DEFAULT_PROFILES_FILE=fastdds_shm.xml): a 640x480 '
                "frame does not fit Fast DDS's default shared memory; across hosts consider "
                'image_transport:=compressed')

    def diagnostics(self, now_s: float):
        """(level, message, {key: value}) for /diagnostics; the rates are since the last call."""
        stats, period = self.stats, self._period
        counts = (self.received, stats.measured, stats.rejected, period.lost)
        since_s, before = (None, None) if self._report is None else self._report
        self._report = (now_s, counts)
        received, measured, rejected, lost = (
            counts if before is None else [a - b for a, b in zip(counts, before)])
        elapsed_s = None if since_s is None else now_s - since_s
        rate_hz = received / elapsed_s if elapsed_s else math.nan
        values: Dict[str, object] = {
            'receive rate [Hz]': rate_hz,
            'stamp rate [Hz]': period.rate_hz if period.rate_hz else math.nan,
            'frames received': self.received, 'frames measured': stats.measured,
            'frames rejected': stats.rejected,
            **{f'rejected {kind}': n for kind, n in stats.rejected_by_kind.items()},
            'frames lost': period.lost, 'gaps': period.gaps,
            'stamps out of order': period.out_of_order,
            'gate': self._estimator.gate_status, 'last rejection': stats.last_rejection,
        }
        if self.received == 0:
            return 'WARN', 'no frames received yet', values
        if received == 0 and before is not None:
            age = now_s - self._last_receive_s
            return 'WARN', f'no frames for {age:.1f} s', values
        if measured == 0 and rejected > 0:
            return 'ERROR', f'every frame rejected: {stats.last_rejection}', values
        problems = []
        if lost:
            problems.append(f'{lost} frame(s) lost')
        if rejected:
            problems.append(f'{rejected} of {received} frame(s) rejected')
        if problems:
            return 'WARN', '; '.join(problems), values
        return 'OK', f'{measured} frame(s) measured', values
