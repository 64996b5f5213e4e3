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

"""The controller node's mode 'grasp': the topics of a grasp glued to a GraspLoop (docs/grip.md).

`ros2 run operator_controller controller --ros-args -p mode:=grasp` (or
`ros2 run operator_controller grasp`). The logic is operator_controller.grasp
(GraspLoop around a GraspController on the default angle law and a
GripForceEstimator); the controller node steps it like any mode, inside its
Supervisor (watchdog, plausibility), AppliedMonitor, clamp to p_max_pa and
0 Pa on stop. This module adds what a grasp needs beyond an angle loop:

* subscribes the chamber pressure (`grasp.pressure_topic`),
  actuator/grip_force_ref (Float64, N) and actuator/grasp (Bool: true
  grasps, false releases);
* pairs each angle with its frame's pressure (FramePairing) before the node
  steps the loop; an angle without a pressure younger than
  `grasp.pressure_timeout_s` steps nothing (the node's watchdog then sends
  0 Pa);
* publishes actuator/grip_force (N, clipped at 0) and actuator/contact
  (Bool) once per step; logs every switch; adds the grasp's state to the
  node's diagnostics.
"""

import math
from typing import Optional

from std_msgs.msg import Bool, Float64

from actuator_ros_utils import topics
from actuator_ros_utils.qos import STATE_PUB_QOS, STATE_SUB_QOS
from actuator_ros_utils.sample_period import SamplePeriodEstimator

from .grasp import (GRASP_MODE, PREFIX, TRACK, GraspLoop, check_grasp_values, make_grasp_loop,
                    unprefixed)
from .grip_estimator import FramePairing

THROTTLE_S = 2.0
#: How often waiting angles are checked for expiry [s].
PAIRING_CHECK_S = 0.02


def grasp_update_refused(before: dict, after: dict) -> Optional[str]:
    """Return why an update of the node's values is refused by the grasp mode, else None.

    A change of mode into or out of 'grasp' (it subscribes topics at start-up)
    and grasp.* values that are invalid together (in any mode) are refused.
    """
    if (before['mode'] == GRASP_MODE) != (after['mode'] == GRASP_MODE):
        return (f"mode {GRASP_MODE} is chosen at start-up only (it subscribes the chamber "
                f"pressure and the grasp topics): {before['mode']} -> {after['mode']} refused")
    try:
        check_grasp_values(after)
    except ValueError as exc:
        return str(exc)
    return None


class GraspMode:
    """The grasp topics of one controller node (module doc); `controller()` builds its loop."""

    def __init__(self, node, values: dict):
        self._node = node
        self.loop: Optional[GraspLoop] = None
        self._values = unprefixed(values)
        self._pairing = FramePairing()
        self._period = SamplePeriodEstimator()
        self._dt_s = values['sample_period_s']
        self._force_pub = node.create_publisher(Float64, topics.GRIP_FORCE, STATE_PUB_QOS)
        self._contact_pub = node.create_publisher(Bool, topics.CONTACT, STATE_PUB_QOS)
        self._force_msg, self._contact_msg = Float64(), Bool()
        node.create_subscription(Float64, self._values['pressure_topic'], self._on_pressure,
                                 STATE_SUB_QOS)
        node.create_subscription(Float64, topics.GRIP_FORCE_REF, self._on_force_ref,
                                 STATE_SUB_QOS)
        node.create_subscription(Bool, topics.GRASP, self._on_grasp, STATE_SUB_QOS)
        node.create_timer(PAIRING_CHECK_S, self._expire)
        self.stale = 0

    # --- the node's hooks ---------------------------------------------------------------
    def controller(self, params, values: dict) -> GraspLoop:
        """Return a new GraspLoop for the node's params and values (ValueError if invalid)."""
        loop = make_grasp_loop(params, values, self._log_switch, previous=self.loop)
        self.loop, self._values = loop, unprefixed(values)
        return loop

    def update_refused(self, updates: dict) -> Optional[str]:
        """Return why the node's parameters may not change now (None: they may)."""
        if self.loop is not None and self.loop.grasp.state != TRACK:
            return f'parameters change only between grasps (now {self.loop.grasp.state})'
        return None

    def angle(self, angle_rad: float) -> None:
        """Take a measured angle [rad]: step the node once it is paired with its pressure."""
        now_s = self._now_s()
        self._dt_s = self._period.add(now_s) or self._dt_s
        pair = self._pairing.angle(now_s, angle_rad, self._dt_s)
        if pair is not None:
            self._step(*pair)

    def values(self) -> dict:
        """/diagnostics of the grasp (state, force reference and estimate, switches)."""
        if self.loop is None:
            return {}
        values = self.loop.grasp.values()
        values.update(grasp_pairing_deferred=self._pairing.deferred,
                      grasp_pairing_uncertain=self._pairing.uncertain,
                      grasp_stale_pressure=self.stale)
        return values

    # --- callbacks ----------------------------------------------------------------------
    def _now_s(self) -> float:
        return self._node.get_clock().now().nanoseconds * 1e-9

    def _log_switch(self, event):
        self._node.get_logger().info(f'grasp: {event.from_state} -> {event.to_state}: '
                                     f'{event.reason}')

    def _on_pressure(self, msg: Float64):
        if not math.isfinite(msg.data):
            return
        pair = self._pairing.pressure(self._now_s(), msg.data)
        if pair is not None:
            self._step(*pair)

    def _on_force_ref(self, msg: Float64):
        try:
            self.loop.grasp.set_force_ref(msg.data)
        except ValueError as exc:
            self._node.get_logger().warning(
                f'{exc}; keeping {self.loop.grasp.force_ref_n:g} N',
                throttle_duration_sec=THROTTLE_S)

    def _on_grasp(self, msg: Bool):
        self.loop.grasp.grasp(msg.data)

    def _expire(self):
        pair = self._pairing.expire(self._now_s(), self._dt_s)
        if pair is not None:
            self._step(*pair)

    def _step(self, angle_rad: float, pressure_pa: float):
        stamp = self._pairing.pressure_s
        if stamp is None or self._now_s() - stamp > self._values['pressure_timeout_s']:
            self.stale += 1
            self._node.get_logger().warning(
                f'no chamber pressure younger than {self._values["pressure_timeout_s"]:g} s on '
                f'{PREFIX}pressure_topic: no command for this angle',
                throttle_duration_sec=THROTTLE_S)
            return
        loop = self.loop
        loop.pressure_pa, steps = pressure_pa, loop.samples
        loop.pairing_certain = self._pairing.certain
        self._node.angle_sample(angle_rad)
        if loop.samples != steps:
            estimate = loop.grasp.estimator.last
            self._force_msg.data = max(float(estimate.force_n), 0.0)
            self._contact_msg.data = bool(estimate.contact)
            self._force_pub.publish(self._force_msg)
            self._contact_pub.publish(self._contact_msg)
