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

"""FrameStream: what the node does per frame, without rclpy (read, measure, count, report)."""

import numpy as np
import pytest

from actuator_model import TABLE1
from actuator_ros_utils.compressed_image import encode
from actuator_ros_utils.image_cdr import ImageCdrWriter
from angle_estimator.frame_stream import FrameStream, Measurement, Rejection
from angle_estimator.parameters import EstimatorParameters
from plant_sim.camera import CameraParameters, CameraRenderer

LOOKS = dict(noise_std=4.0, blur_sigma_px=1.0, illumination_gradient=0.4)
NS = 1_000_000_000


@pytest.fixture(scope='module')
def renderer():
    return CameraRenderer(CameraParameters(**LOOKS), TABLE1.length_m)


@pytest.fixture
def cdr(renderer):
    """Serialize the Image of `angle` at `stamp_ns`, as a raw subscription gets it."""
    writers = {}

    def make(angle, stamp_ns, encoding='rgb8'):
        writer = writers.setdefault(encoding, ImageCdrWriter(480, 640, encoding))
        image = renderer.render(angle).image
        return writer.serialize(*divmod(stamp_ns, NS), image[:, :, ::-1]
                                if encoding == 'bgr8' else image)
    return make


def test_raw_frames_give_angle_stamp_and_velocity_from_successive_stamps(cdr):
    stream = FrameStream()
    first = stream.process_raw(cdr(1.0, 10 * NS), receive_s=0.0)
    assert isinstance(first, Measurement) and first.velocity_rad_s is None
    assert first.angle_rad == pytest.approx(1.0, abs=0.02) and first.stamp_ns == 10 * NS
    second = stream.process_raw(cdr(1.3, 10 * NS + NS // 10, 'bgr8'), receive_s=5.0)
    assert second.angle_rad == pytest.approx(1.3, abs=0.02)
    # From the stamps (0.1 s apart), not from the receive times (5 s apart).
    assert second.velocity_rad_s == pytest.approx((second.angle_rad - first.angle_rad) / 0.1,
                                                  rel=1e-9)
    # A rejected frame in between: the velocity spans the two measured frames.
    assert isinstance(stream.process_raw(b'\x00\x01\x00\x00', 5.1), Rejection)
    third = stream.process_raw(cdr(1.5, 10 * NS + 3 * NS // 10), receive_s=5.2)
    assert third.velocity_rad_s == pytest.approx((third.angle_rad - second.angle_rad) / 0.2,
                                                 rel=1e-9)
    # A stamp running backwards (a replay): no velocity for that frame.
    assert stream.process_raw(cdr(1.5, 9 * NS), receive_s=5.3).velocity_rad_s is None


def test_unstamped_frames_take_the_receive_time_and_never_mix_with_stamps(cdr):
    stream = FrameStream()
    assert stream.process_raw(cdr(2.0, 0), 1.0).stamp_ns == 0
    unstamped = stream.process_raw(cdr(2.2, 0), 1.5)
    assert unstamped.velocity_rad_s == pytest.approx(
        (unstamped.angle_rad - 2.0) / 0.5, abs=0.1)
    assert stream.process_raw(cdr(2.2, 7 * NS), 1.6).velocity_rad_s is None
    assert stream.stamp_period.samples == 1  # only the stamped frame feeds the loss count


@pytest.mark.parametrize('buffer, words', [
    (b'', 'not even the 4 B encapsulation header'),
    (b'\x00\x01\x00\x00\x00\x00\x00\x00', 'truncated buffer'),
])
def test_unreadable_messages_are_counted_as_image_and_reset_the_tracking(cdr, buffer, words):
    stream = FrameStream()
    stream.process_raw(cdr(1.0, NS), 0.0)
    rejection = stream.process_raw(buffer, 0.1)
    assert rejection.kind == 'image' and words in rejection.reason
    assert stream.estimator._tracks == [None, None]  # the next good frame starts afresh
    assert stream.stats.rejected_by_kind['image'] == 1 and stream.stats.last_rejection \
        == rejection.reason
    assert isinstance(stream.process_raw(cdr(3.0, 2 * NS), 0.2), Measurement)


def test_an_unexpected_error_while_reading_is_internal_and_the_stream_goes_on(cdr):
    stream = FrameStream()

    def broken():
        raise RuntimeError('boom')
    rejection = stream._frame(NS, broken, 0.0)
    assert rejection == Rejection('unexpected RuntimeError: boom', 'internal')
    assert stream.stats.rejected_by_kind['internal'] == 1
    assert isinstance(stream.process_raw(cdr(1.0, 2 * NS), 0.1), Measurement)


def test_compressed_frames_and_their_errors(renderer):
    stream = FrameStream()
    image = renderer.render(-2.0).image
    jpeg = encode(image, 'rgb8', 'jpeg')
    png = encode(image[:, :, ::-1].copy(), 'bgr8', 'png')
    assert stream.process_compressed(jpeg.format, jpeg.data, NS, 0.0).angle_rad == \
        pytest.approx(-2.0, abs=0.02)
    result = stream.process_compressed(png.format, png.data, 2 * NS, 0.1)
    assert result.angle_rad == pytest.approx(-2.0, abs=0.02) and result.stamp_ns == 2 * NS
    mono = encode(image[:, :, :1].copy(), 'mono8', 'jpeg')
    for fmt, data, words in [(mono.format, mono.data, 'no colour to find the markers by'),
                             (jpeg.format, jpeg.data[:200], 'corrupt or truncated'),
                             ('rgb8; tiff compressed bgr8', jpeg.data,
                              "codec 'tiff' is not supported")]:
        rejection = stream.process_compressed(fmt, data, 3 * NS, 0.2)
        assert rejection.kind == 'image' and words in rejection.reason, rejection
    assert stream.stats.rejected_by_kind['image'] == 3 and stream.stats.measured == 2


def test_lost_frames_one_warning_and_the_counts_in_diagnostics(renderer):
    stream = FrameStream()
    writer = ImageCdrWriter(480, 640, 'rgb8')
    np.copyto(writer.pixels, renderer.render(1.0).image)
    assert stream.diagnostics(0.0)[:2] == ('WARN', 'no frames received yet')
    for k in [k for k in range(30) if k not in (10, 11, 12, 20)]:  # 100 Hz, 3 + 1 missing
        writer.set_stamp_ns(5 * NS + k * NS // 100)
        assert isinstance(stream.process_raw(writer.to_bytes(), 0.01 * k), Measurement)
        warning = stream.loss_warning()
        if k == 13:
            assert warning.startswith('3 frame(s) lost') and '100 Hz' in warning
            assert 'Fast DDS profile' in warning
        else:
            assert warning is None, (k, warning)
    assert (stream.lost, stream.stamp_period.gaps) == (4, 2)
    level, message, values = stream.diagnostics(1.0)
    assert (level, message) == ('WARN', '4 frame(s) lost')
    assert values['frames lost'] == 4 and values['frames received'] == 26
    assert values['stamp rate [Hz]'] == pytest.approx(100.0)
    assert values['frames measured'] == 26 and values['gaps'] == 2


def test_diagnostics_levels_and_rates_since_the_last_report(cdr):
    stream = FrameStream()
    stream.process_raw(cdr(1.0, NS), 0.0)
    stream.diagnostics(1.0)
    for k in range(5):
        stream.process_raw(cdr(1.0, (2 + k) * NS), 1.2 + 0.1 * k)
    level, message, values = stream.diagnostics(2.0)
    assert (level, message) == ('OK', '5 frame(s) measured')
    assert values['receive rate [Hz]'] == pytest.approx(5.0)
    assert values['gate'].startswith('calibrated') and values['rejected off_locus'] == 0
    assert stream.diagnostics(4.5)[:2] == ('WARN', 'no frames for 2.9 s')
    grey = ImageCdrWriter(480, 640, 'rgb8').serialize(20, 0, np.full((480, 640, 3), 90, np.uint8))
    stream.process_raw(grey, 4.6)
    level, message, values = stream.diagnostics(5.0)
    assert level == 'ERROR' and message.startswith('every frame rejected: blue root marker')
    assert values['rejected root_not_found'] == 1 and values['frames rejected'] == 1
    stream.process_raw(grey, 5.1)
    stream.process_raw(cdr(1.0, 21 * NS), 5.2)
    assert stream.diagnostics(6.0)[:2] == ('WARN', '1 of 2 frame(s) rejected')


def test_new_parameters_keep_the_counts(cdr):
    stream = FrameStream()
    stream.process_raw(cdr(1.0, NS), 0.0)
    stream.process_raw(b'', 0.1)
    stream.set_parameters(EstimatorParameters(method='paper'))
    assert stream.params.method == 'paper'
    stream.process_raw(cdr(1.0, 2 * NS), 0.2)
    stats = stream.stats
    assert (stats.measured, stats.rejected, stats.rejected_by_kind['image']) == (2, 1, 1)
    assert 'encapsulation header' in stats.last_rejection
