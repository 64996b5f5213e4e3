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

"""`ros2 run operator_controller grip_estimator`: grip force and contact without a force sensor.

Subscribes actuator/angle (Float64, rad) and the chamber pressure
(`pressure_topic`: plant/pressure in simulation, actuator/pressure_measured
on the bench; Float64, Pa). Per angle sample it publishes actuator/grip_force
(Float64, N: the head-on tip force, 0 when the estimate is negative: a
contact only pushes) and actuator/contact (Bool), and /diagnostics about once
a second. The estimator is operator_controller.grip_estimator (docs/grip.md);
this node only glues it to ROS. Every contact switch is logged.
"""

import math
import sys

from rclpy.node import Node
from std_msgs.msg import Bool, Float64

from actuator_ros_utils import topics
from actuator_ros_utils.diagnostics import DiagnosticsPublisher
from actuator_ros_utils.node_main import run_node
from actuator_ros_utils.parameters import declare_parameters, make_set_parameters_callback
from actuator_ros_utils.qos import STATE_PUB_QOS, STATE_SUB_QOS
from actuator_ros_utils.sample_period import SamplePeriodEstimator

from .grip_estimator import SPECS, FramePairing, GripForceEstimator, estimator_parameters

SUMMARY = ('Grip force from the moment balance (docs/grip.md): actuator/angle + chamber '
           'pressure -> actuator/grip_force [N], actuator/contact.')
THROTTLE_S = 2.0


class GripEstimatorNode(Node):
    """Holds one GripForceEstimator; an estimate per angle sample with a fresh pressure."""

    def __init__(self, **kwargs):
        super().__init__('grip_estimator', **kwargs)
        self._values = declare_parameters(self, SPECS)
        self._estimator = GripForceEstimator(estimator_parameters(self._values))
        self._pressure = None
        self.samples = self.stale = self.rejected = 0
        self._period, self._pairing, self._dt = SamplePeriodEstimator(), FramePairing(), 0.1
        self._force_pub = self.create_publisher(Float64, topics.GRIP_FORCE, STATE_PUB_QOS)
        self._contact_pub = self.create_publisher(Bool, topics.CONTACT, STATE_PUB_QOS)
        self.create_subscription(Float64, topics.ANGLE, self._on_angle, STATE_SUB_QOS)
        self.create_subscription(Float64, self._values['pressure_topic'], self._on_pressure,
                                 STATE_SUB_QOS)
        self.create_timer(0.02, self._expire)
        DiagnosticsPublisher(self, 'grip force estimate', self._diagnostics, hardware_id=(
            f'actuator on {self.resolve_topic_name(topics.ANGLE)}'))
        self.add_on_set_parameters_callback(make_set_parameters_callback(SPECS, self._apply))
        self.get_logger().info(f"grip estimator: pressure from {self._values['pressure_topic']}, "
                               f"contact on {self._values['contact_on_n']:g} N / off "
                               f"{self._values['contact_off_n']:g} N")

    @property
    def estimator(self) -> GripForceEstimator:
        return self._estimator

    def _now_s(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _apply(self, updates: dict):
        values = dict(self._values, **updates)
        params = estimator_parameters(values)   # ValueError -> refused, nothing changed
        self._estimator = GripForceEstimator(params)
        self._values = values
        self.get_logger().info(f'parameters changed ({", ".join(sorted(updates))}): estimate '
                               'restarted (calibration from the next approach)')
        return None

    def _on_pressure(self, msg: Float64):
        if not math.isfinite(msg.data):
            self.rejected += 1
            self.get_logger().warning(f'ignoring non-finite pressure {msg.data!r}',
                                      throttle_duration_sec=THROTTLE_S)
            return
        self._pressure = msg.data
        pair = self._pairing.pressure(self._now_s(), msg.data)
        if pair is not None:
            self._process(*pair)

    def _on_angle(self, msg: Float64):
        now = self._now_s()
        # dt: the median of the angles' arrival intervals, so one late angle does not look
        # like a fast motion (arrival jitter over DDS)
        self._dt = self._period.add(now) or self._dt
        pair = self._pairing.angle(now, msg.data, self._dt)
        if pair is not None:
            self._process(*pair)

    def _expire(self):
        pair = self._pairing.expire(self._now_s(), self._dt)
        if pair is not None:
            self._process(*pair)

    def _process(self, angle_rad: float, pressure_pa: float):
        try:
            if self._pairing.pressure_s is None or \
                    self._now_s() - self._pairing.pressure_s > self._values['pressure_timeout_s']:
                self.stale += 1
                self.get_logger().warning(
                    f"no pressure on {self._values['pressure_topic']} for "
                    f"{self._values['pressure_timeout_s']:g} s: no estimate",
                    throttle_duration_sec=THROTTLE_S)
                return
            was = self._estimator.contact
            certain = self._pairing.certain   # see FramePairing: an unsure pair only estimates
            estimate = self._estimator.update(angle_rad, pressure_pa, self._dt, learn=certain,
                                              switch_on=certain)
            self.samples += 1
            if estimate.contact != was:
                self.get_logger().info(
                    f"{'contact' if estimate.contact else 'contact released'}: estimate "
                    f'{estimate.force_n * 1e3:.4g} mN at {angle_rad:.4g} rad, '
                    f'{pressure_pa:.6g} Pa')
            self._force_pub.publish(Float64(data=max(estimate.force_n, 0.0)))
            self._contact_pub.publish(Bool(data=bool(estimate.contact)))
        except ValueError as exc:
            self.rejected += 1
            self.get_logger().warning(f'angle sample refused: {exc}',
                                      throttle_duration_sec=THROTTLE_S)
        except Exception as exc:  # noqa: BLE001 - a callback must never take the node down
            self.get_logger().error(f'sample failed: {type(exc).__name__}: {exc}',
                                    throttle_duration_sec=THROTTLE_S)

    def _diagnostics(self):
        e = self._estimator.last
        values = {'grip_force_n': max(e.force_n, 0.0), 'raw_force_n': e.force_n,
                  'contact_moment_n_m': e.moment_n_m, 'contact': e.contact,
                  'noise_floor_n': e.noise_std_n, 'stiffness_ratio': e.scale,
                  'offset_pa': e.offset_pa, 'armed': self._estimator.armed,
                  'calibration_samples': self._estimator.calibration_samples,
                  'contact_switches': self._estimator.switches, 'samples': self.samples,
                  'calibration_rejected': self._estimator.calibration_rejected,
                  'paired_late': self._pairing.deferred,
                  'paired_uncertain': self._pairing.uncertain,
                  'stale_pressure': self.stale, 'rejected': self.rejected}
        if self._pressure is None:
            return 'WARN', f"no pressure on {self._values['pressure_topic']} yet", values
        if not self._estimator.armed:
            return 'OK', 'calibrating on the approach (contact detection not armed)', values
        return 'OK', f"{'contact' if e.contact else 'free'}: {max(e.force_n, 0.0) * 1e3:.3g} mN", \
            values


def main(args=None):
    return run_node(GripEstimatorNode, 'ros2 run operator_controller grip_estimator', SUMMARY,
                    SPECS, args)


if __name__ == '__main__':
    sys.exit(main())
