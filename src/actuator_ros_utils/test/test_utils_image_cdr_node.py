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

"""image_cdr over real rclpy and DDS: pre-serialized frames in, raw bytes out."""

import time

import numpy as np
import pytest
from numpy.testing import assert_array_equal
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Image

from actuator_ros_utils.image_cdr import PIXEL_FORMATS, ImageCdrWriter, decode_image

# Reliable both ways so that the test checks the bytes, not the loss of a best-effort hop.
QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                 reliability=ReliabilityPolicy.RELIABLE)


def frame(index, shape, dtype=np.uint8):
    """Pixels that differ per frame index, so a delivered frame names the one it was."""
    rng = np.random.default_rng(index)
    return rng.integers(0, np.iinfo(dtype).max, shape, dtype=dtype, endpoint=True)


@pytest.mark.node
@pytest.mark.parametrize('height, width, encoding, pad, frame_id', [
    (480, 640, 'rgb8', 0, 'camera_optical_frame'),
    (13, 17, 'bgra8', 3, 'f' * 257),
    (1, 1, 'mono8', 0, ''),
])
def test_pre_serialized_frames_cross_dds_intact(ros_context, height, width, encoding, pad,
                                                frame_id):
    import rclpy
    context, executor, spin_until = ros_context
    talker = rclpy.create_node('cdr_talker', context=context)
    listener = rclpy.create_node('cdr_listener', context=context)
    for node in (talker, listener):
        executor.add_node(node)
    channels = PIXEL_FORMATS[encoding][0]
    writer = ImageCdrWriter(height, width, encoding, frame_id=frame_id,
                            step=width * channels + pad)
    pub_raw = talker.create_publisher(Image, 'cdr_test/pre_serialized', QOS)
    pub_msg = talker.create_publisher(Image, 'cdr_test/message', QOS)
    messages, raw_from_bytes, raw_from_message = {}, {}, {}
    listener.create_subscription(Image, 'cdr_test/pre_serialized',
                                 lambda m: messages.setdefault(m.header.stamp.sec, m), QOS)
    listener.create_subscription(Image, 'cdr_test/pre_serialized',
                                 lambda b: raw_from_bytes.setdefault(decode_image(b).stamp.sec, b),
                                 QOS, raw=True)
    listener.create_subscription(Image, 'cdr_test/message',
                                 lambda b: raw_from_message.setdefault(decode_image(b).stamp.sec,
                                                                       b), QOS, raw=True)
    assert spin_until(lambda: pub_raw.get_subscription_count() == 2
                      and pub_msg.get_subscription_count() == 1, 20.0)
    sent, shape = {}, (height, width, channels)

    def publish_next():
        index = len(sent) + 1
        writer.pixels[:] = frame(index, shape)
        writer.set_stamp(index, 1000 + index)
        sent[index] = writer.to_bytes()
        pub_raw.publish(sent[index])
        pub_msg.publish(_message(index, writer, frame(index, shape)))

    # Publish until every subscription holds a frame (discovery completes on its own time);
    # a pause between frames lets the executor serve all three subscriptions.
    last = [-1.0]

    def all_received():
        done = bool(messages and raw_from_bytes and raw_from_message)
        if not done and time.monotonic() - last[0] > 0.2:
            publish_next()
            last[0] = time.monotonic()
        return done
    assert spin_until(all_received, 20.0), (
        f'sent {len(sent)} frames; received {len(messages)} messages, {len(raw_from_bytes)} '
        f'pre-serialized raw, {len(raw_from_message)} serialized by rclpy')

    for index, msg in messages.items():  # an ordinary subscriber reads the bytes as an Image
        assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (index, 1000 + index)
        assert msg.header.frame_id == frame_id
        assert (msg.height, msg.width, msg.encoding, msg.step) == (height, width, encoding,
                                                                   writer.step)
        data = np.frombuffer(bytes(msg.data), np.uint8).reshape(height, writer.step)
        assert_array_equal(data[:, :width * channels].reshape(shape), frame(index, shape))
    for index, raw in raw_from_bytes.items():  # the bytes arrive as they were sent
        assert raw == sent[index], f'frame {index}: {len(raw)} B back for {len(sent[index])} B'
    for index, raw in raw_from_message.items():  # rclpy-serialized frames decode too
        image = decode_image(raw)
        assert image.stamp == (index, 1000 + index) and image.frame_id == frame_id
        assert (image.height, image.width, image.encoding) == (height, width, encoding)
        assert_array_equal(image.pixels, frame(index, shape))


def _message(index, writer, pixels):
    msg = Image()
    msg.header.stamp.sec, msg.header.stamp.nanosec = index, 1000 + index
    msg.header.frame_id = writer.frame_id
    msg.height, msg.width, msg.encoding = writer.height, writer.width, writer.encoding
    msg.step = writer.step
    pad = writer.step - pixels.shape[1] * pixels.shape[2]
    padded = np.zeros((writer.height, writer.step), np.uint8)
    padded[:, :writer.step - pad] = pixels.reshape(writer.height, -1)
    msg.data = padded.tobytes()
    return msg
