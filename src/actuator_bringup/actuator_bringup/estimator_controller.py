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

r"""`ros2 run actuator_bringup estimator_controller`: estimator and controller in one process.

The same two nodes as `ros2 run angle_estimator estimator` and `ros2 run
operator_controller controller` (node names `estimator` and `controller`,
their parameters, topics, QoS, diagnostics and fail-safe behaviour), built
in one process and spun by one executor. Each measured angle goes from the
estimator to the controller by a direct call, as rclcpp's intra-process
communication would hand it over, before the estimator publishes it on
actuator/angle for everyone else: the controller does not subscribe to
actuator/angle, so it sees each angle once. This takes the angle's
middleware hop (publish, delivery, wake-up, take) out of the camera frame
-> pressure command path; docs/latency.md has the figures.

Parameters: give each node's file as usual, e.g.

    ros2 run actuator_bringup estimator_controller --ros-args \
        --params-file estimator.yaml --params-file operator.yaml

A `/**` file reaches both nodes in one process; each takes the names it
declares (the two nodes declare no name in common), and a name that
neither declares refuses start-up (exit code 2), as with the single nodes.
Sections keyed `estimator:` / `controller:` work as well.

Faults: the controller's own step failures go safe as in the lone node
(0 Pa, reset, bumpless resume). Anything else the hand-off raises is
logged (throttled) by the estimator, which still publishes the angle; the
controller then sends no command for that angle, and if that goes on the
applier's command timeout takes the pressure to 0 Pa.

Stopping: SIGINT/SIGTERM -> the controller sends 0 Pa first, then both
nodes go. If this process dies, the applier's own command timeout takes
the pressure to 0 Pa (plant_sim's and the regulator driver's, as when a
lone controller dies).
"""

import sys

from actuator_ros_utils.node_main import run_node
from actuator_ros_utils.parameters import reject_unknown_overrides
from angle_estimator.estimator_node import SPECS as ESTIMATOR_SPECS
from angle_estimator.estimator_node import EstimatorNode
from operator_controller.controller_node import SPECS as CONTROLLER_SPECS
from operator_controller.controller_node import ControllerNode

PROGRAM = 'ros2 run actuator_bringup estimator_controller'
SUMMARY = ('The angle estimator and the operator controller in one process: '
           'camera/image_raw -> actuator/angle [rad] (published, and handed to the controller '
           'without a middleware hop) -> actuator/pressure_cmd [Pa]. Parameters of both nodes.')
#: Both nodes' parameters (no name is declared by both: test_estimator_controller checks it).
SPECS = [*ESTIMATOR_SPECS, *CONTROLLER_SPECS]


def make_nodes(**node_kwargs):
    """Build [controller, estimator], wired; the controller first, so it stops (0 Pa) first.

    `node_kwargs` go to both nodes (tests pass a context). A refusal
    destroys what was built and raises.
    """
    made = []
    try:
        controller = ControllerNode(subscribe_angle=False, reject_unknown=False, **node_kwargs)
        made.append(controller)
        estimator = EstimatorNode(angle_listener=controller.angle_sample, reject_unknown=False,
                                  **node_kwargs)
        made.append(estimator)
        reject_unknown_overrides(controller, estimator)
    except Exception:
        for node in reversed(made):
            node.destroy_node()
        raise
    return made


def main(args=None):
    return run_node(make_nodes, PROGRAM, SUMMARY, SPECS, args)


if __name__ == '__main__':
    sys.exit(main())
