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

"""The camera and regulator nodes over real rclpy in this process (private context)."""

import cv2
import numpy as np
import pytest
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import CompressedImage, Image
from std_msgs.msg import Float64

from actuator_drivers.camera_node import CameraNode
from actuator_drivers.regulator_node import RegulatorNode
from actuator_ros_utils.compressed_image import decode
from actuator_ros_utils.qos import IMAGE_SUB_QOS, STATE_PUB_QOS, STATE_SUB_QOS
from actuator_ros_utils.topics import IMAGE, IMAGE_COMPRESSED, PRESSURE_CMD, PRESSURE_OUT

pytestmark = pytest.mark.node


def overrides(**values):
    return [Parameter(name, value=value) for name, value in values.items()]


def test_camera_node_replays_a_folder_stamped_bgr8_and_counts_a_broken_file(
        ros_context, tmp_path, monkeypatch):
    context, executor, spin_until = ros_context
    for index in range(3):
        image = np.zeros((40, 60, 3), np.uint8)
        image[:, :, 2] = 50 * (index + 1)  # red channel in BGR
        cv2.imwrite(str(tmp_path / f'f{index}.png'), image)
    (tmp_path / 'f1b.png').write_bytes(b'broken')  # between f1 and f2 in natural order
    # What the node publishes, taken where it publishes: its capture thread starts with the
    # node, and over DDS a frame sent before a subscriber matched, or one a reader starved
    # for two periods has not acknowledged when the depth-2 reliable writer (IMAGE_PUB_QOS)
    # replaces it, is lost (two loaded fresh-clone runs received 2 of the 3): the
    # transport's business, not the node's. Over DDS the frames that arrive must be those.
    published, publish = [], CameraNode._publish

    def spy(self, image, stamp):
        published.append((int(image[0, 0, 2]), stamp.nanoseconds))
        return publish(self, image, stamp)
    monkeypatch.setattr(CameraNode, '_publish', spy)
    node = CameraNode(context=context, parameter_overrides=overrides(
        device=str(tmp_path), frame_rate_hz=10.0, width_px=30, height_px=20,
        frame_id='bench_camera'))
    received = []   # one node both publishes and listens: enough for the message contents
    node.create_subscription(Image, IMAGE, received.append,
                             QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
    executor.add_node(node)
    assert spin_until(lambda: node.driver.ended, 20.0)
    assert node.driver.counters.frames == 3 and node.driver.counters.skipped == 1
    assert [red for red, _ in published] == [50, 100, 150]
    stamps = [stamp for _, stamp in published]
    assert stamps == sorted(stamps) and stamps[0] > 0
    spin_until(lambda: len(received) == 3, 2.0)
    assert received, 'no frame over DDS'
    reds = [int(np.frombuffer(f.data, np.uint8).reshape(20, 30, 3)[0, 0, 2]) for f in received]
    assert [(r, f.header.stamp.sec * 10**9 + f.header.stamp.nanosec)
            for r, f in zip(reds, received)] == [p for p in published if p[0] in reds]
    assert all(f.encoding == 'bgr8' and f.step == 90 and f.header.frame_id == 'bench_camera'
               for f in received)
    level, _, values = node._fill()
    assert level == 'WARN' and values['skipped frames'] == 1


def test_camera_node_publishes_compressed_frames_while_subscribed(ros_context, tmp_path):
    context, executor, spin_until = ros_context
    image = np.zeros((48, 64, 3), np.uint8)
    image[:, :32] = (200, 60, 20)  # blue half, dark half in BGR
    cv2.imwrite(str(tmp_path / 'only.png'), image)
    node = CameraNode(context=context, parameter_overrides=overrides(
        device=str(tmp_path), loop=True, frame_rate_hz=50.0, compressed=True, jpeg_quality=90))
    executor.add_node(node)
    raw, compressed = [], []
    node.create_subscription(Image, IMAGE, raw.append, IMAGE_SUB_QOS)
    node.create_subscription(CompressedImage, IMAGE_COMPRESSED, compressed.append, IMAGE_SUB_QOS)
    assert spin_until(lambda: len(compressed) >= 2 and raw, 20.0)
    msg = compressed[-1]
    assert msg.format == 'bgr8; jpeg compressed bgr8' and msg.header.frame_id
    decoded = decode(bytes(msg.data), msg.format)
    assert decoded.encoding == 'bgr8'
    error = np.abs(decoded.pixels.astype(float) - image)
    assert error.mean() < 3.0 and error[:, :24].max() < 8 and error[:, 40:].max() < 8  # JPEG
    np.testing.assert_array_equal(np.frombuffer(raw[-1].data, np.uint8).reshape(48, 64, 3),
                                  image)  # the raw frame is lossless


def test_camera_node_refuses_a_missing_file(ros_context, tmp_path):
    context, _, _ = ros_context
    with pytest.raises(ValueError, match='no such file'):
        CameraNode(context=context,
                   parameter_overrides=overrides(device=str(tmp_path / 'none.avi')))


def test_regulator_falls_to_zero_on_a_silent_firmware_says_it_once_and_recovers(
        ros_context, firmware, capfd):
    context, executor, spin_until = ros_context
    node = RegulatorNode(context=context, parameter_overrides=overrides(
        backend='serial', port=firmware.port, ack_timeout_s=0.05, retry_initial_s=0.05,
        retry_max_s=0.1, command_timeout_s=5.0))
    executor.add_node(node)
    out = []
    node.create_subscription(Float64, PRESSURE_OUT, lambda m: out.append(m.data), STATE_SUB_QOS)
    pub = node.create_publisher(Float64, PRESSURE_CMD, STATE_PUB_QOS)

    def commanded(pressure_pa, condition):
        def once():
            pub.publish(Float64(data=pressure_pa))
            return spin_until(condition, 0.05)
        return spin_until(once, 10.0)

    assert commanded(12.5e3, lambda: 'SET 512' in firmware.received())
    assert spin_until(lambda: out and abs(out[-1] - 512 / 4095 * 100e3) < 1e-6, 5.0)
    firmware.mode = 'silent'
    assert spin_until(lambda: out and out[-1] == 0.0, 10.0)  # fault: 0 Pa reported
    hellos = firmware.received().count('HELLO')
    assert spin_until(lambda: firmware.received().count('HELLO') >= hellos + 3, 10.0)  # retries
    firmware.mode = 'ok'
    assert commanded(12.5e3, lambda: firmware.received()[-1:] == ['SET 512'])
    node.on_shutdown()
    assert firmware.received()[-1] == 'SET 0'
    assert spin_until(lambda: out[-1] == 0.0, 5.0)
    err = capfd.readouterr().err
    assert err.count('output is 0 Pa') == 1, err  # said once, not once per retry
    assert 'back; it was' in err
