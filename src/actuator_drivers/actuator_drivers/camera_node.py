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

"""`ros2 run actuator_drivers camera`: V4L2 camera, video file or image folder -> camera/image_raw.

Glue only. A capture thread runs the pure CameraDriver (camera_driver.py):
it opens the source (retrying a missing or unplugged camera with back-off,
never a crash loop), takes each frame, stamps it with the ROS time of the
capture and publishes it as a bgr8 sensor_msgs/Image with the project's
image publisher QoS, pre-serialized: the frame is copied once, into a
reused CDR buffer (actuator_ros_utils.image_cdr), and no Python Image is
built. With compressed:=true it also publishes camera/image_raw/compressed
(actuator_ros_utils.compressed_image) while someone subscribes. Frames that
fail to decode are skipped and counted; /diagnostics reports frames, skips,
reconnections and the last problem.
"""

import sys
import threading
import time

import cv2
import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import CompressedImage, Image

from actuator_ros_utils.compressed_image import COMPRESSION_SPECS, encode
from actuator_ros_utils.diagnostics import DiagnosticsPublisher
from actuator_ros_utils.image_cdr import ImageCdrWriter
from actuator_ros_utils.node_main import run_node
from actuator_ros_utils.parameters import declare_parameters, make_set_parameters_callback
from actuator_ros_utils.qos import IMAGE_PUB_QOS
from actuator_ros_utils.topics import IMAGE, IMAGE_COMPRESSED

from .camera_driver import CAMERA_SPECS, CameraDriver, build_camera_config
from .frame_source import make_source

SPECS = CAMERA_SPECS + COMPRESSION_SPECS
_COMPRESSION_NAMES = tuple(spec.name for spec in COMPRESSION_SPECS)
SUMMARY = ('Camera driver: a V4L2 camera, a video file or a folder of images -> '
           f'{IMAGE} (sensor_msgs/Image, bgr8, stamped at capture).')
THROTTLE_S = 2.0
JOIN_TIMEOUT_S = 2.0


class CameraNode(Node):
    """Holds a CameraDriver (composition) and publishes what it captures."""

    def __init__(self, **kwargs):
        super().__init__('camera', **kwargs)
        cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_ERROR)  # ours say more
        values = declare_parameters(self, SPECS)
        config = build_camera_config(values)  # ValueError -> exit 2
        self._frame_id = config.frame_id
        self._compression = {name: values[name] for name in _COMPRESSION_NAMES}
        self._writer = None
        source = make_source(config.spec, config.width_px, config.height_px,
                             config.frame_rate_hz, config.loop)
        self._driver = CameraDriver(source, config.frame_rate_hz, self._now, config.width_px,
                                    config.height_px, config.backoff)
        self._pub = self.create_publisher(Image, IMAGE, IMAGE_PUB_QOS)
        self._compressed_pub = self.create_publisher(
            CompressedImage, IMAGE_COMPRESSED, IMAGE_PUB_QOS) if config.compressed else None
        self._diagnostics = DiagnosticsPublisher(self, 'camera', self._fill,
                                                 hardware_id=str(config.spec.target))
        self._last_frames = (0, time.monotonic())
        self.add_on_set_parameters_callback(make_set_parameters_callback(SPECS, self._apply))
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._capture_loop, name='camera-capture',
                                        daemon=True)
        self._thread.start()

    @property
    def driver(self) -> CameraDriver:
        return self._driver

    def _now(self):
        return self.get_clock().now()

    def _apply(self, updates: dict):
        self._frame_id = updates.get('frame_id', self._frame_id)
        self._compression = dict(self._compression, **{
            name: value for name, value in updates.items() if name in _COMPRESSION_NAMES})
        return None

    def _capture_loop(self) -> None:
        while not self._stop.is_set():
            try:
                event = self._driver.poll(time.monotonic())
                if event is not None:
                    self._handle(event)
                if self._driver.ended:
                    return
            except Exception as exc:  # noqa: BLE001 - the capture thread must go on
                if not self.context.ok():
                    return  # rclpy shut down under us: nothing left to publish to
                self.get_logger().error(f'capture failed: {type(exc).__name__}: {exc}',
                                        throttle_duration_sec=THROTTLE_S)
                self._stop.wait(0.1)
            self._stop.wait(self._driver.wait_s(time.monotonic()))

    def _handle(self, event) -> None:
        log = self.get_logger()
        if event.kind == 'frame':
            self._publish(event.image, event.stamp)
        elif event.kind == 'skipped':
            log.warning(f'frame skipped ({self._driver.counters.skipped} so far): '
                        f'{event.message}', throttle_duration_sec=THROTTLE_S)
        elif event.kind == 'opened':
            log.info(f'capturing from {event.message}')
        elif event.kind in ('open_failed', 'lost'):
            what = 'cannot open the source' if event.kind == 'open_failed' else 'source lost'
            log.error(f'{what}: {event.message}; retrying in {event.retry_in_s:.3g} s')
        elif event.kind == 'ended':
            log.info(f'{event.message}: replay ended after {self._driver.counters.frames} '
                     'frames (loop:=true replays it for ever)')

    def _publish(self, image, stamp) -> None:
        height, width = image.shape[:2]
        writer = self._writer
        if writer is None or (writer.height, writer.width, writer.frame_id) != (
                height, width, self._frame_id):  # a new size or frame_id: a new buffer
            writer = self._writer = ImageCdrWriter(height, width, 'bgr8', self._frame_id)
        np.copyto(writer.pixels, image)
        writer.set_stamp_ns(stamp.nanoseconds)
        self._pub.publish(writer.to_bytes())
        if self._compressed_pub is not None and self._compressed_pub.get_subscription_count():
            options = self._compression
            coded = encode(image, 'bgr8', options['compressed_format'],
                           options['jpeg_quality'], options['png_level'])
            msg = CompressedImage(format=coded.format, data=coded.data)
            msg.header.stamp = stamp.to_msg()
            msg.header.frame_id = writer.frame_id
            self._compressed_pub.publish(msg)

    def _fill(self):
        counters = self._driver.counters
        frames, since = self._last_frames
        now = time.monotonic()
        rate_hz = (counters.frames - frames) / max(now - since, 1e-9)
        self._last_frames = (counters.frames, now)
        level = 'OK' if self._driver.is_open else ('WARN' if self._driver.ended else 'ERROR')
        return level, counters.state, {
            'source': self._driver.source.description, 'frames': counters.frames,
            'skipped frames': counters.skipped, 'rate_hz': rate_hz, 'opens': counters.opens,
            'failed opens': counters.failed_opens, 'lost': counters.lost,
            'last problem': counters.last_problem}

    def destroy_node(self):
        self._stop.set()
        if self._thread.is_alive() and self._thread is not threading.current_thread():
            self._thread.join(JOIN_TIMEOUT_S)
        if not self._thread.is_alive():  # else it is stuck in the driver: leave it the source
            self._driver.close()
        return super().destroy_node()


def main(args=None):
    return run_node(CameraNode, 'ros2 run actuator_drivers camera', SUMMARY, SPECS, args)


if __name__ == '__main__':
    sys.exit(main())
