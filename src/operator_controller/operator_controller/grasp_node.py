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

"""`ros2 run operator_controller grasp`: approach, grip with a force, release (docs/grip.md).

Subscribes actuator/angle (Float64, rad), the chamber pressure
(`pressure_topic`), actuator/angle_ref (Float64, rad), actuator/grip_force_ref
(Float64, N) and actuator/grasp (Bool: true grasps, false releases).
Publishes actuator/pressure_cmd (Float64, Pa; one per angle sample),
actuator/grip_force (N), actuator/contact (Bool) and /diagnostics. The logic
is operator_controller.grasp (GraspController on the default angle
controller of make_controller and a GripForceEstimator); this node only
glues it. Safety: no angle for watchdog_timeout_s -> 0 Pa until angles are
back; 0 Pa when it stops (run_node calls on_shutdown); every command inside
[0, max_pressure_pa] and under the force limit's pressure.
"""

import math
import sys

from rclpy.clock import Clock, ClockType
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from std_msgs.msg import Bool, Float64

from actuator_ros_utils import topics
from actuator_ros_utils.diagnostics import DiagnosticsPublisher
from actuator_ros_utils.node_main import run_node
from actuator_ros_utils.parameters import declare_parameters, make_set_parameters_callback
from actuator_ros_utils.qos import (REFERENCE_LATCHED_SUB_QOS, REFERENCE_SUB_QOS, STATE_PUB_QOS,
                                   STATE_SUB_QOS)
from actuator_ros_utils.sample_period import SamplePeriodEstimator

from .controller import make_controller
from .grasp import SPECS as GRASP_SPECS
from .grasp import GraspController, grasp_parameters
from .grip_estimator import SPECS as ESTIMATOR_SPECS
from .grip_estimator import FramePairing, GripForceEstimator, estimator_parameters
from .parameters import ControllerParameters

SPECS = ESTIMATOR_SPECS + GRASP_SPECS
SUMMARY = ('Grasp: angle tracking, contact from the model, force regulation to '
           'actuator/grip_force_ref, release (docs/grip.md).')
THROTTLE_S = 2.0
SAFE_PRESSURE_PA = 0.0


class GraspNode(Node):
    """Holds one GraspController; a command per angle sample with a fresh pressure."""

    def __init__(self, **kwargs):
        super().__init__('grasp', **kwargs)
        self._values = declare_parameters(self, SPECS)
        self._grasp = self._make()
        self._angle_ref = 0.0
        self._pressure = None
        self._pairing, self._dt = FramePairing(), 0.1
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._last_angle_steady = None
        self.timed_out = False
        self._period = SamplePeriodEstimator()  # dt: median of the arrival intervals
        self._cmd_pub = self.create_publisher(Float64, topics.PRESSURE_CMD, STATE_PUB_QOS)
        self._force_pub = self.create_publisher(Float64, topics.GRIP_FORCE, STATE_PUB_QOS)
        self._contact_pub = self.create_publisher(Bool, topics.CONTACT, STATE_PUB_QOS)
        self.create_subscription(Float64, topics.ANGLE, self._on_angle, STATE_SUB_QOS)
        self.create_subscription(Float64, self._values['pressure_topic'], self._on_pressure,
                                 STATE_SUB_QOS)
        # as the controller: one subscription matches any publisher, one gets a latched sample
        self.create_subscription(Float64, topics.ANGLE_REF, self._on_angle_ref, REFERENCE_SUB_QOS)
        quiet = SubscriptionEventCallbacks(incompatible_qos=lambda _event: None)
        self.create_subscription(Float64, topics.ANGLE_REF, self._on_angle_ref,
                                 REFERENCE_LATCHED_SUB_QOS, event_callbacks=quiet)
        self.create_subscription(Float64, topics.GRIP_FORCE_REF, self._on_force_ref,
                                 STATE_SUB_QOS)
        self.create_subscription(Bool, topics.GRASP, self._on_grasp, STATE_SUB_QOS)
        self.create_timer(0.02, self._watchdog)
        DiagnosticsPublisher(self, 'grasp', self._diagnostics, hardware_id=(
            f'actuator on {self.resolve_topic_name(topics.PRESSURE_CMD)}'))
        self.add_on_set_parameters_callback(make_set_parameters_callback(SPECS, self._apply))
        self.get_logger().info(f"grasp: force limit {self._values['force_limit_n']:g} N, "
                               f"max pressure {self._values['max_pressure_pa']:g} Pa")

    @property
    def grasp(self) -> GraspController:
        return self._grasp

    def _make(self, values=None):
        values = self._values if values is None else values
        return GraspController(make_controller(ControllerParameters(p_max_pa=min(
            values['max_pressure_pa'], ControllerParameters().max_pressure_pa))),
            GripForceEstimator(estimator_parameters(values)), grasp_parameters(values),
            on_switch=lambda e: self.get_logger().info(
                f'grasp: {e.from_state} -> {e.to_state}: {e.reason}'))

    def _apply(self, updates: dict):
        values = dict(self._values, **updates)
        grasp = self._make(values)       # ValueError -> refused, nothing changed
        if self._grasp.state != 'track':
            return f'parameters change only between grasps (now {self._grasp.state})'
        grasp.set_force_ref(self._grasp.force_ref_n)
        self._grasp, self._values = grasp, values
        return None

    def _now_s(self):
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_pressure(self, msg):
        if math.isfinite(msg.data):
            self._pressure = msg.data
            pair = self._pairing.pressure(self._now_s(), msg.data)
            if pair is not None:
                self._process(*pair)

    def _on_angle_ref(self, msg):
        if math.isfinite(msg.data) and msg.data >= 0.0:
            self._angle_ref = msg.data
        else:
            self.get_logger().warning(f'ignoring angle reference {msg.data!r}; keeping '
                                      f'{self._angle_ref:g} rad', throttle_duration_sec=THROTTLE_S)

    def _on_force_ref(self, msg):
        try:
            self._grasp.set_force_ref(msg.data)
        except ValueError as exc:
            self.get_logger().warning(f'{exc}; keeping {self._grasp.force_ref_n:g} N',
                                      throttle_duration_sec=THROTTLE_S)

    def _on_grasp(self, msg):
        self._grasp.grasp(msg.data)

    def _on_angle(self, msg):
        now = self._now_s()
        self._dt = self._period.add(now) or self._dt   # the median of the arrival intervals
        pair = self._pairing.angle(now, msg.data, self._dt)
        if pair is not None:
            self._process(*pair)

    def _process(self, angle_rad, pressure_pa):
        try:
            if self._pairing.pressure_s is None or \
                    self._now_s() - self._pairing.pressure_s > self._values['pressure_timeout_s']:
                self.get_logger().warning('no fresh chamber pressure: no command',
                                          throttle_duration_sec=THROTTLE_S)
                return
            command = self._grasp.update(angle_rad, pressure_pa, self._angle_ref, self._dt)
            self._last_angle_steady = self._steady.now().nanoseconds * 1e-9
            if self.timed_out:
                self.timed_out = False
                self.get_logger().info('angles are back: commands resume')
            self._publish(command)
            e = self._grasp.estimator.last
            self._force_pub.publish(Float64(data=max(e.force_n, 0.0)))
            self._contact_pub.publish(Bool(data=bool(e.contact)))
        except ValueError as exc:
            self.get_logger().warning(f'angle sample refused: {exc}',
                                      throttle_duration_sec=THROTTLE_S)
        except Exception as exc:  # noqa: BLE001 - a callback must never take the node down
            self.get_logger().error(f'sample failed: {type(exc).__name__}: {exc}',
                                    throttle_duration_sec=THROTTLE_S)

    def _watchdog(self):
        pair = self._pairing.expire(self._now_s(), self._dt)
        if pair is not None:
            self._process(*pair)
        if self._last_angle_steady is None or self.timed_out:
            return
        if self._steady.now().nanoseconds * 1e-9 - self._last_angle_steady > \
                self._values['watchdog_timeout_s']:
            self.timed_out = True
            self._publish(SAFE_PRESSURE_PA)
            self.get_logger().error(f"no angle for {self._values['watchdog_timeout_s']:g} s: "
                                    'command set to 0 Pa until angles are back')

    def _publish(self, pressure_pa):
        self._cmd_pub.publish(Float64(data=float(pressure_pa)))

    def on_shutdown(self):
        """Called by run_node on SIGINT, SIGTERM or an error: the last command is 0 Pa."""
        self._publish(SAFE_PRESSURE_PA)
        self.get_logger().info('stopping: command set to 0 Pa')

    def _diagnostics(self):
        values = self._grasp.values()
        values['timed_out'] = self.timed_out
        level = 'ERROR' if self.timed_out else 'OK'
        return level, f"{values['grasp_state']}: {values['grip_force_n'] * 1e3:.3g} mN", values


def main(args=None):
    return run_node(GraspNode, 'ros2 run operator_controller grasp', SUMMARY, SPECS, args)


if __name__ == '__main__':
    sys.exit(main())
