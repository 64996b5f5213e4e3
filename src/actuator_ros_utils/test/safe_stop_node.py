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

"""A node for the run_node tests: publishes 5.0 on `value` every 20 ms, 0.0 from on_shutdown.

A message on `fail` makes its subscription callback raise (an error while running).
"""

import sys

from rclpy.node import Node
from std_msgs.msg import Float64

from actuator_ros_utils.node_main import run_node
from actuator_ros_utils.param_spec import ParamSpec
from actuator_ros_utils.parameters import declare_parameters
from actuator_ros_utils.qos import STATE_PUB_QOS

SPECS = (ParamSpec('level', 5.0, 'value published while running', '1', 0.0, 10.0),
         ParamSpec('fail_on_start', False, 'raise from the constructor'))


class SafeStopNode(Node):
    def __init__(self):
        super().__init__('safe_stop')
        values = declare_parameters(self, SPECS)
        if values['fail_on_start']:
            raise RuntimeError('asked to fail')
        self._pub = self.create_publisher(Float64, 'value', STATE_PUB_QOS)
        self.create_timer(0.02, lambda: self._pub.publish(Float64(data=values['level'])))
        self.create_subscription(Float64, 'fail', self._fail, STATE_PUB_QOS)

    def _fail(self, _msg):
        raise RuntimeError('asked to fail while running')

    def on_shutdown(self):
        self._pub.publish(Float64(data=0.0))


if __name__ == '__main__':
    sys.exit(run_node(SafeStopNode, 'safe_stop', 'test node', SPECS))
