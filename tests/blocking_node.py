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

"""A node for the stop tests: its callback blocks the main thread in C code.

Publishes `level` (Pa) on actuator/pressure_cmd every 20 ms, as a controller would; a
message on `block` makes its callback wait 30 s inside rcl_wait (an executor of its own with
nothing to do: the GIL is released, no Python signal handler can run meanwhile). SIGINT or
SIGTERM must still end it within 1 s with 0 Pa sent (docs/safety.md, section 6).
With --stop-blocks its on_shutdown first waits 30 s in C as well, as a publish blocked in
the middleware would (ros2/rmw#209): the process must still end within 1 s.
"""

import sys

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from std_msgs.msg import Empty, Float64

from actuator_ros_utils import topics
from actuator_ros_utils.node_main import run_node
from actuator_ros_utils.qos import STATE_PUB_QOS

LEVEL_PA = 5000.0
BLOCK_S = 30.0
STOP_BLOCKS = '--stop-blocks' in sys.argv


class BlockingNode(Node):
    def __init__(self):
        super().__init__('blocking')
        self._pub = self.create_publisher(Float64, topics.PRESSURE_CMD, STATE_PUB_QOS)
        self.create_timer(0.02, lambda: self._pub.publish(Float64(data=LEVEL_PA)))
        self.create_subscription(Empty, 'block', self._block, 10)

    def _block(self, _msg):
        inner = SingleThreadedExecutor(context=rclpy.get_default_context())
        inner.spin_once(timeout_sec=BLOCK_S)   # nothing to do: waits in C for BLOCK_S

    def on_shutdown(self):
        if STOP_BLOCKS:
            self._block(None)
        self._pub.publish(Float64(data=0.0))


if __name__ == '__main__':
    sys.exit(run_node(BlockingNode, 'blocking', 'stop test node', ()))
