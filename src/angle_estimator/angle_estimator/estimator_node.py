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

"""`ros2 run angle_estimator estimator`: camera/image_raw -> actuator/angle [rad], joint_states.

Glue only: parameters -> `node_parameters.build_parameters` ->
`frame_stream.FrameStream` (which holds the AngleEstimator); each frame ->
`FrameStream.process_*` -> publish. With `image_transport: raw` (default)
the node takes camera/image_raw serialized (a `raw=True` subscription) and
reads header and pixels from the CDR bytes without building a Python
message; with `image_transport: compressed` it takes
camera/image_raw/compressed (sensor_msgs/CompressedImage, JPEG or PNG as
image_transport's compressed plugin writes it).

Per measured frame: actuator/angle (std_msgs/Float64, rad) and joint_states
(sensor_msgs/JointState: `joint_name`, position [rad], velocity [rad/s]
from the previous measured frame, empty while unknown; stamped with the
image's stamp). The estimator publishes joint_states itself, not an adapter
from actuator/angle: Float64 has no header, so only the node that sees the
image knows the stamp the angle belongs to, and an adapter would add a hop.

A frame that cannot be measured (unreadable message, unsupported encoding,
a marker missing, no blob the geometry gate accepts, anything unexpected)
publishes no angle: a throttled warning with the reason, the running count
on angle_estimator/rejected_frames (std_msgs/UInt64), and /diagnostics
(about 1 Hz: receive rate, frames measured, rejected by kind, lost from gaps
in the stamps, gate status). Lost frames also get one warning.
"""

import sys
import time
from typing import Callable, Optional

from rclpy.node import Node
from sensor_msgs.msg import CompressedImage, Image, JointState
from std_msgs.msg import Float64, UInt64

from actuator_ros_utils import topics
from actuator_ros_utils.diagnostics import DiagnosticsPublisher
from actuator_ros_utils.node_main import run_node
from actuator_ros_utils.parameters import (changed, declare_parameters,
                                           make_set_parameters_callback)
from actuator_ros_utils.qos import IMAGE_SUB_QOS, STATE_PUB_QOS
from actuator_ros_utils.throttle import Throttle, log_throttled

from .frame_stream import FrameStream, Measurement
from .node_parameters import ESTIMATOR_NAMES, ESTIMATOR_SPECS, NODE_SPECS, SPECS, \
    build_parameters
from .param_file import NODE_NAME

__all__ = ['ESTIMATOR_SPECS', 'NODE_SPECS', 'SPECS', 'EstimatorNode', 'main']

REJECTED_TOPIC = 'angle_estimator/rejected_frames'
SUMMARY = (f'Bending angle of the actuator from {topics.IMAGE} (or {topics.IMAGE_COMPRESSED} '
           'with image_transport:=compressed; red tip, blue root marker) -> '
           f'{topics.ANGLE} [rad] and {topics.JOINT_STATES}; rejected frames counted on '
           f'{REJECTED_TOPIC} and {topics.DIAGNOSTICS}.')
_NS = 1_000_000_000


class EstimatorNode(Node):
    """The estimator node; holds a FrameStream (composition) and publishes what it measures.

    `angle_listener(angle_rad)`, if given, is called with each measured angle
    before it is published: a node in the same process (the controller of
    `ros2 run actuator_bringup estimator_controller`) gets it without a
    middleware hop. `reject_unknown=False` leaves the check for parameter
    overrides that no node declares to whoever builds several nodes in one
    process (`reject_unknown_overrides(node, *others)`).
    """

    def __init__(self, *, angle_listener: Optional[Callable[[float], None]] = None,
                 reject_unknown: bool = True, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        self._angle_listener = angle_listener
        try:
            self._values = declare_parameters(self, SPECS, reject_unknown=reject_unknown)
            params, self._settings = build_parameters(self._values)
        except Exception:
            self.destroy_node()  # refused: release the node (and its name's /rosout) now
            raise
        self._stream = FrameStream(params)
        self._throttle = Throttle(self._settings.warn_period_s)
        self._angle_pub = self.create_publisher(Float64, topics.ANGLE, STATE_PUB_QOS)
        self._angle_msg = Float64()
        self._joint_pub = self.create_publisher(JointState, topics.JOINT_STATES, STATE_PUB_QOS)
        self._rejected_pub = self.create_publisher(UInt64, REJECTED_TOPIC, STATE_PUB_QOS)
        if self._settings.image_transport == 'compressed':
            self.create_subscription(CompressedImage, topics.IMAGE_COMPRESSED,
                                     self._on_compressed, IMAGE_SUB_QOS)
        else:
            # Serialized frames: no CDR -> Python message conversion (docs/latency.md).
            self.create_subscription(Image, topics.IMAGE, self._on_raw, IMAGE_SUB_QOS,
                                     raw=True)
        camera = topics.IMAGE_COMPRESSED if self._settings.image_transport == 'compressed' \
            else topics.IMAGE
        self._diagnostics = DiagnosticsPublisher(
            self, 'angle estimation', self._fill,
            hardware_id=f'camera on {self.resolve_topic_name(camera)}')
        self.add_on_set_parameters_callback(make_set_parameters_callback(SPECS, self._apply))

    # ---- what tests and tools read -------------------------------------------------------
    @property
    def params(self):
        return self._stream.params

    @property
    def settings(self):
        return self._settings

    @property
    def stream(self) -> FrameStream:
        return self._stream

    @property
    def measured_frames(self) -> int:
        return self._stream.stats.measured

    @property
    def rejected_frames(self) -> int:
        return self._stream.stats.rejected

    @property
    def last_rejection(self) -> str:
        return self._stream.stats.last_rejection

    # ---- parameters ------------------------------------------------------------------------
    def _apply(self, updates):
        """Accept an update only if the whole new set is consistent (ValueError: refused)."""
        updates = changed(updates, self._values)
        if not updates:
            return None   # the values in force (a dump loaded back): nothing to do
        params, settings = build_parameters(updates, self._stream.params, self._settings)
        if ESTIMATOR_NAMES & set(updates):
            self._stream.set_parameters(params)
        self._settings = settings
        self._values = dict(self._values, **updates)
        return None

    # ---- frames ------------------------------------------------------------------------------
    def _on_raw(self, buffer: bytes) -> None:
        self._handle(lambda: self._stream.process_raw(buffer, time.monotonic()))

    def _on_compressed(self, msg: CompressedImage) -> None:
        stamp = msg.header.stamp
        self._handle(lambda: self._stream.process_compressed(
            msg.format, msg.data, stamp.sec * _NS + stamp.nanosec, time.monotonic()))

    def _handle(self, process) -> None:
        try:
            result = process()
            if isinstance(result, Measurement):
                self._publish(result)
            else:
                self._rejected(result.reason)
            warning = self._stream.loss_warning()
            if warning:
                self.get_logger().warning(warning)
        except Exception as exc:  # noqa: BLE001 -- a callback must never raise
            self._warn('handling', self.get_logger().error,
                       f'frame handling failed: {type(exc).__name__}: {exc}')

    def _publish(self, result: Measurement) -> None:
        if self._angle_listener is not None:
            try:  # an in-process controller: its command goes out before the angle
                self._angle_listener(result.angle_rad)
            except Exception as exc:  # noqa: BLE001 -- the angle is published regardless
                self._warn('listener', self.get_logger().error,
                           f'in-process angle listener failed: {type(exc).__name__}: {exc}')
        self._angle_msg.data = result.angle_rad   # one message, reused
        self._angle_pub.publish(self._angle_msg)  # first: the controller waits
        joint = JointState(name=[self._settings.joint_name], position=[result.angle_rad])
        if result.velocity_rad_s is not None:
            joint.velocity = [result.velocity_rad_s]
        if result.stamp_ns:
            joint.header.stamp.sec, joint.header.stamp.nanosec = divmod(result.stamp_ns, _NS)
        else:  # an unstamped image: the time it was measured
            joint.header.stamp = self.get_clock().now().to_msg()
        self._joint_pub.publish(joint)

    def _rejected(self, reason: str) -> None:
        count = self.rejected_frames
        self._rejected_pub.publish(UInt64(data=count))
        self._warn('rejected', self.get_logger().warning,
                   f'frame rejected ({count} so far): {reason}')

    def _warn(self, key, log, text: str) -> None:
        # Our own throttle: rclpy's raises when warn_period_s changes for a call site.
        self._throttle.period_s = self._settings.warn_period_s
        log_throttled(log, self._throttle, key, text)

    def _fill(self):
        level, message, values = self._stream.diagnostics(time.monotonic())
        topic = topics.IMAGE_COMPRESSED if self._settings.image_transport == 'compressed' \
            else topics.IMAGE
        return level, message, {'topic': self.resolve_topic_name(topic), **values}


def main(args=None):
    return run_node(EstimatorNode, 'ros2 run angle_estimator estimator', SUMMARY, SPECS, args)


if __name__ == '__main__':
    sys.exit(main())
