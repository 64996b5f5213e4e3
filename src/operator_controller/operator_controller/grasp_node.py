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

"""`ros2 run operator_controller grasp`: the controller node in mode 'grasp', named grasp.

The same node as `ros2 run operator_controller controller --ros-args -p
mode:=grasp` (controller_node.py with grasp_mode.py): approach by angle
tracking, contact from the model, force regulation to
actuator/grip_force_ref, release (docs/grip.md), with the controller's
watchdog, plausibility gate, applied-command check, p_max_pa clamp and 0 Pa
on stop. Its parameters are the controller's (the grasp's as grasp.*);
`mode` is fixed to grasp.
"""

import sys

from rclpy.parameter import Parameter

from actuator_ros_utils.node_main import run_node

from .controller_node import SPECS, ControllerNode
from .grasp import GRASP_MODE

SUMMARY = ('Grasp (the controller node in mode grasp): angle tracking, contact from the '
           'model, force regulation to actuator/grip_force_ref, release (docs/grip.md).')
NODE_NAME = 'grasp'


def grasp_node(**kwargs) -> ControllerNode:
    """Return the controller node in mode 'grasp', named grasp (kwargs: rclpy.Node's)."""
    overrides = [*kwargs.pop('parameter_overrides', []), Parameter('mode', value=GRASP_MODE)]
    cli_args = list(kwargs.pop('cli_args', None) or ['--ros-args'])
    cli_args += ['-r', f'__node:={NODE_NAME}']
    return ControllerNode(parameter_overrides=overrides, cli_args=cli_args, **kwargs)


def main(args=None):
    return run_node(grasp_node, 'ros2 run operator_controller grasp', SUMMARY, SPECS, args)


if __name__ == '__main__':
    sys.exit(main())
