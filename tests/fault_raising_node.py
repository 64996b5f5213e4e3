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

"""A node for the fault suite: an error that escapes a callback into run_node's spin loop.

Publishes `level` (Pa) on actuator/pressure_cmd every 20 ms, as a controller would; a
message on `fail` makes its callback raise. run_node must then call on_shutdown (0 Pa) while
the context is still valid, print one line and exit 1 (docs/safety.md).
"""

import sys

from rclpy.node import Node
from std_msgs.msg import Empty, Float64

from actuator_ros_utils import topics
from actuator_ros_utils.node_main import run_node
from actuator_ros_utils.qos import STATE_PUB_QOS

LEVEL_PA = 5000.0


class RaisingNode(Node):
    def __init__(self):
        super().__init__('raising')
        self._pub = self.create_publisher(Float64, topics.PRESSURE_CMD, STATE_PUB_QOS)
        self.create_timer(0.02, lambda: self._pub.publish(Float64(data=LEVEL_PA)))
        self.create_subscription(Empty, 'fail', self._fail, 10)

    def _fail(self, _msg):
        raise RuntimeError('an error nobody caught')

    def on_shutdown(self):
        self._pub.publish(Float64(data=0.0))


if __name__ == '__main__':
    sys.exit(run_node(RaisingNode, 'raising', 'fault suite test node', ()))
