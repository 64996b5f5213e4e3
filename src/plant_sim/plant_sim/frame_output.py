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

"""The plant's camera topics: pre-serialized raw frames and, on demand, compressed ones.

Glue between the renderer and rclpy, split from plant_node.py. The renderer
draws straight into the pixel view of one reused serialized
sensor_msgs/Image (actuator_ros_utils.image_cdr.ImageCdrWriter); per frame
only the stamp and the pixels that changed are rewritten, and the bytes are
copied once, into the `bytes` that Publisher.publish takes. No Python Image
message is built and rclpy does not serialize one.

With `compressed` on, camera/image_raw/compressed (sensor_msgs/CompressedImage,
`format` as image_transport's compressed plugin writes it) is advertised and
encoded from the same pixels, only while someone subscribes to it; with it
off the topic is not advertised at all (the publisher goes with the setting).
"""

import time

from sensor_msgs.msg import CompressedImage, Image

from actuator_ros_utils import compressed_image, topics
from actuator_ros_utils.image_cdr import ImageCdrWriter
from actuator_ros_utils.qos import IMAGE_PUB_QOS

_NS = 1_000_000_000


class FrameOutput:
    """Publishers of camera/image_raw and camera/image_raw/compressed for one node."""

    def __init__(self, node):
        self._node = node
        self._raw = node.create_publisher(Image, topics.IMAGE, IMAGE_PUB_QOS)
        self._compressed = None   # advertised only with `compressed` on
        self._writer = None
        self._codec = None
        self._stamp = (0, 0)

    def configure(self, camera_params, settings) -> None:
        """(Re)build the outgoing buffer for this size, encoding and frame_id; set the codec.

        `settings`: the node's NodeSettings (frame_id, compressed, compressed_format,
        jpeg_quality, png_level). A new buffer is a new `pixels` array, which
        CameraRenderer.render_into then fills completely.
        """
        frame_id = settings.frame_id
        shape = (camera_params.height_px, camera_params.width_px)
        w = self._writer
        if w is None or (w.height, w.width, w.encoding, w.frame_id) != (
                *shape, camera_params.encoding, frame_id):
            self._writer = ImageCdrWriter(*shape, camera_params.encoding, frame_id=frame_id)
        self._codec = settings if settings.compressed else None
        if settings.compressed and self._compressed is None:
            self._compressed = self._node.create_publisher(
                CompressedImage, topics.IMAGE_COMPRESSED, IMAGE_PUB_QOS)
        elif not settings.compressed and self._compressed is not None:
            self._node.destroy_publisher(self._compressed)
            self._compressed = None

    @property
    def pixels(self):
        """(height, width, 3) uint8 view of the next frame's pixels in the outgoing buffer."""
        return self._writer.pixels

    def publish(self, stamp_ns: int) -> None:
        """Publish the frame now in `pixels`, stamped stamp_ns [ns] in the node's time base."""
        self._stamp = divmod(int(stamp_ns), _NS)
        self._writer.set_stamp(*self._stamp)
        self._raw.publish(self._writer.to_bytes())

    def publish_compressed(self):
        """Publish the same frame on /compressed if asked for and subscribed.

        Return (size [B], encoding time [s]), else None. Call after publish() (and after
        anything more urgent: a JPEG takes milliseconds, see docs/plant_sim.md).
        """
        if self._codec is None or self._compressed is None \
                or self._compressed.get_subscription_count() == 0:
            return None
        return self._publish_compressed(*self._stamp)

    def _publish_compressed(self, sec: int, nanosec: int):
        codec, w = self._codec, self._writer
        start = time.perf_counter()
        payload = compressed_image.encode(w.pixels, w.encoding, codec.compressed_format,
                                          jpeg_quality=codec.jpeg_quality,
                                          png_level=codec.png_level)
        seconds = time.perf_counter() - start
        msg = CompressedImage(format=payload.format, data=payload.data)
        msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
        msg.header.frame_id = w.frame_id
        self._compressed.publish(msg)
        return len(payload.data), seconds
