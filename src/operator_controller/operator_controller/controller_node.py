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

"""`ros2 run operator_controller controller`: the operator-based controller node (or a baseline).

Subscribes actuator/angle (Float64, rad) and actuator/angle_ref (Float64, rad);
publishes actuator/pressure_cmd (Float64, Pa), one command per plausible
angle sample, and /diagnostics. The control law lives in
operator_controller.controller, the parameters in node_parameters, the
fail-safe state machines (plausibility, start-up grace, watchdog, safe
state) in supervisor, the sample-period schedule in scheduling, the running
robustness estimate in rest_levels; this node only glues them to ROS. It
sends 0 Pa when it stops for any catchable reason (run_node calls on_shutdown).
In mode grasp (`-p mode:=grasp`) the law is grasp.GraspLoop and grasp_mode
adds the grasp's topics (docs/grip.md); the machinery above is the same.
"""

import math
import sys
import time

from rclpy.clock import Clock, ClockType
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import Float64

from actuator_model.overrides import refused_update
from actuator_ros_utils.diagnostics import DiagnosticsPublisher
from actuator_ros_utils.parameters import (changed, declare_parameters,
                                           make_set_parameters_callback)
from actuator_ros_utils.node_main import run_node
from actuator_ros_utils import topics
from actuator_ros_utils.qos import (REFERENCE_LATCHED_SUB_QOS, REFERENCE_SUB_QOS,
                                   STATE_PUB_QOS, STATE_SUB_QOS)

from .applied import (BACK, FROZEN_LOG, LOST, RESUMED_LOG, STEP, AppliedMonitor,
                      settle_time_s)
from .controller import check_reference, make_controller, state_values
from .grasp import GRASP_MODE, MODE_SPECS
from .grasp_mode import GraspMode, grasp_update_refused
from .node_parameters import SPECS as LOOP_SPECS
from .node_parameters import build_parameters, load_actuator_file, plausible_angle_limit_rad
from .rest_levels import RestLevels, robustness_values
from .scheduling import SampleTiming
from .supervisor import STEP as STEP_VERDICT
from .supervisor import (IGNORED, IMPLAUSIBLE, NONFINITE, RESUME, RUNNING, SAFE_PRESSURE_PA,
                         Supervisor, reject_message)

SUMMARY = ('Operator-based nonlinear controller (robust right coprime factorization, '
           'Sudani et al. 2018, Fig. 6), the paper loop or a baseline PI: actuator/angle + '
           'actuator/angle_ref -> actuator/pressure_cmd.')
THROTTLE_S = 2.0
#: The node's parameters: the control law's and, for mode grasp, grasp.* (declared in every
#: mode, so that one YAML serves all).
SPECS = LOOP_SPECS + MODE_SPECS
#: Where appliers report the pressure they apply (the plant, a regulator driver).
APPLIED_TOPICS = (topics.PRESSURE_TRUE, topics.PRESSURE_OUT, topics.PRESSURE_MEASURED)


def applied_monitor(params, period_s: float) -> AppliedMonitor:
    """Return the AppliedMonitor for the nominal lag of `params` and the sample period [s].

    Settled: applied.settle_time_s of the nominal lag; stale: three sample periods
    (plant/pressure comes with the frames) and at least MIN_STALE_S.
    """
    lag = params.lag
    return AppliedMonitor(lag.regulator_time_constant_s, lag.tube_delay_s, settle_time_s(lag),
                          stale_s=3.0 * period_s, immediate_topics=(topics.PRESSURE_OUT,))


class ControllerNode(Node):
    """Holds one controller (make_controller), a Supervisor, SampleTiming and RestLevels.

    With `subscribe_angle=False` the node takes its angles only through
    `angle_sample` (an estimator in the same process calls it; see
    actuator_bringup.estimator_controller); `reject_unknown=False` as in
    EstimatorNode.
    """

    def __init__(self, *, subscribe_angle: bool = True, reject_unknown: bool = True, **kwargs):
        super().__init__('controller', **kwargs)
        self._values = values = declare_parameters(self, SPECS, reject_unknown=reject_unknown)
        self._file_actuator = load_actuator_file(values)  # actuator_yaml is read-only
        self._params = build_parameters(values, self._file_actuator)
        self._grasp_mode = GraspMode(self, values) if values['mode'] == GRASP_MODE else None
        self._controller = self._make_controller(self._params, values)
        self._reference = values['reference']
        self._last_angle = None
        self._last_command = SAFE_PRESSURE_PA
        self.rejected_references = 0
        self.supervisor = Supervisor(values['watchdog_timeout_s'], values['startup_grace_s'],
                                     plausible_angle_limit_rad(self._params, values))
        self.timing = SampleTiming(self._controller)  # period from the angles' arrival times
        self.rest = RestLevels()
        self._pub = self.create_publisher(Float64, topics.PRESSURE_CMD, STATE_PUB_QOS)
        self._command_msg = Float64()
        self.applied = applied_monitor(self._params, values['sample_period_s'])
        self._probation = None   # [first command after a start, since when it is held] or None
        for topic in APPLIED_TOPICS:
            self.create_subscription(Float64, topic, self._applied_callback(topic),
                                     STATE_SUB_QOS)
        if subscribe_angle:
            self.create_subscription(Float64, topics.ANGLE, self._on_angle, STATE_SUB_QOS)
        # Two subscriptions: one matches any publisher, one gets a latched reference. A
        # volatile publisher (ros2 topic pub) cannot match the latched one: expected, no warning.
        self.create_subscription(Float64, topics.ANGLE_REF, self._on_reference, REFERENCE_SUB_QOS)
        quiet = SubscriptionEventCallbacks(incompatible_qos=lambda _event: None)
        self.create_subscription(Float64, topics.ANGLE_REF, self._on_reference,
                                 REFERENCE_LATCHED_SUB_QOS, event_callbacks=quiet)
        # Watchdog and grace run on the steady clock: a paused simulation clock must
        # not hold a pressure. The sample period is measured on the node's clock.
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._timer = None
        self._restart_timer()
        self.diagnostics = DiagnosticsPublisher(
            self, 'control loop', self._diagnostics,
            hardware_id=f'actuator on {self.resolve_topic_name(topics.PRESSURE_CMD)}')
        self.add_on_set_parameters_callback(make_set_parameters_callback(SPECS, self._apply))
        self.get_logger().info(
            f'controller: mode {self._params.mode}, commands in [{self._params.p_min_pa:g}, '
            f'{self._params.max_pressure_pa:.6g}] Pa, reference {self._reference:g} rad; '
            f'waiting up to {values["startup_grace_s"]:g} s for the first angle')

    @property
    def controller(self):
        return self._controller

    @property
    def grasp_mode(self):
        """The GraspMode of mode 'grasp' (grasp_mode.py), else None."""
        return self._grasp_mode

    def _make_controller(self, params, values):
        if self._grasp_mode is None:
            return make_controller(params)
        return self._grasp_mode.controller(params, values)

    @property
    def reference_rad(self) -> float:
        return self._reference

    @staticmethod
    def _now_s() -> float:
        # The steady clock the watchdog timer runs on: rcl's steady time is CLOCK_MONOTONIC,
        # as is time.monotonic(), without building an rclpy Time per angle.
        return time.monotonic()

    def _restart_timer(self):
        if self._timer is not None:
            self.destroy_timer(self._timer)
        sup = self.supervisor
        period_s = min(sup.watchdog_timeout_s, sup.startup_grace_s, 0.5) / 5.0
        self._timer = self.create_timer(period_s, self._check, clock=self._steady)

    def _apply(self, updates: dict):
        updates = changed(updates, self._values)
        if not updates:
            return None   # the values in force (a dump loaded back): nothing to do
        if set(updates) == {'reference'}:
            # What actuator/angle_ref does: the controller carries on, no rebuild.
            self._reference = check_reference(self._params, updates['reference'])
            self._values = dict(self._values, reference=self._reference)
            return None
        values = dict(self._values, **updates)
        params = build_parameters(values, self._file_actuator)  # ValueError -> rejected
        refused = refused_update(updates, params.actuator) or grasp_update_refused(
            self._values, values) or (self._grasp_mode and self._grasp_mode.update_refused(
                updates))
        if refused:
            return refused
        reference = values['reference'] if 'reference' in updates else self._reference
        check_reference(params, reference)  # the reference in force must stay valid
        controller = self._make_controller(params, values)
        if self._last_angle is not None and self.supervisor.state == RUNNING:
            controller.track(self._last_command, self._last_angle, reference)
        self._log_period(self.timing.watch.attach(controller))  # the period measured so far
        sup = self.supervisor
        sup.watchdog_timeout_s = values['watchdog_timeout_s']
        sup.startup_grace_s = values['startup_grace_s']
        sup.angle_limit_rad = plausible_angle_limit_rad(params, values)
        if {'watchdog_timeout_s', 'startup_grace_s'} & set(updates):
            self._restart_timer()
        self._values, self._params, self._controller = values, params, controller
        self._reference = reference
        return None

    def _on_reference(self, msg: Float64):
        try:
            self._reference = check_reference(self._params, msg.data)
        except ValueError as exc:
            self.rejected_references += 1
            self.get_logger().warning(f'{exc}; keeping {self._reference:g} rad',
                                      throttle_duration_sec=THROTTLE_S)
            return
        if self._reference != self._values['reference']:
            # The parameter follows the topic: `ros2 param get` shows the reference in
            # force, and loading a dump of it sets what the loop tracks already.
            self.set_parameters([Parameter('reference', value=self._reference)])

    def _applied_callback(self, topic):
        def callback(msg: Float64):
            self.applied.reported(topic, msg.data, self._now_s())
        return callback

    def _commands_applied(self, now_s: float) -> str:
        """Return the AppliedMonitor's verdict for this sample (graph counts refreshed), logged."""
        monitor = self.applied
        monitor.graph(self._pub.get_subscription_count(),
                      {topic: self.count_publishers(topic) for topic in APPLIED_TOPICS})
        verdict = monitor.check(now_s)
        if verdict == LOST:
            self.get_logger().warning(
                f'{FROZEN_LOG} ({monitor.reason}): control frozen (no '
                f'integration, no estimation), command set to the safe pressure '
                f'{SAFE_PRESSURE_PA:g} Pa until an applier follows again')
        elif verdict == BACK:
            self.get_logger().info(f'{RESUMED_LOG}: control resumed from the applied pressure')
        return verdict

    def _report_now(self) -> None:
        """Publish /diagnostics at once: the loop froze, resumed, or held or released a start.

        Whoever waits for the loop to run (an experiment's runner before its first step)
        sees the change within the DDS latency, not up to one diagnostics period later.
        """
        self.diagnostics.publish()

    def _on_angle(self, msg: Float64):
        if self._grasp_mode is not None:
            self._grasp_mode.angle(msg.data)   # paired with its frame's pressure first
        else:
            self.angle_sample(msg.data)

    def angle_sample(self, angle_rad: float) -> None:
        """One measured angle [rad]: check it, run the control law, publish the command."""
        y, sup = float(angle_rad), self.supervisor
        verdict = sup.angle(y, self._now_s())
        if verdict in (NONFINITE, IMPLAUSIBLE):
            count = sup.nonfinite if verdict == NONFINITE else sup.implausible
            self.get_logger().warning(reject_message(verdict, y, count, sup.angle_limit_rad),
                                      throttle_duration_sec=THROTTLE_S)
            return
        if verdict == IGNORED:
            return
        # Arrival times on the node's clock (use_sim_time is followed).
        t_s = self.get_clock().now().nanoseconds * 1e-9
        dt_s, message = self.timing.arrive(t_s)
        self._log_period(message)
        self._last_angle = y
        now_s = self._now_s()
        applied = self._commands_applied(now_s)
        if applied not in (STEP, BACK):
            # Frozen: nobody applies the commands, so stepping would only wind up.
            self._probation = None
            self._publish(SAFE_PRESSURE_PA)
            if applied == LOST:
                self._report_now()
            return
        if applied == STEP and verdict != RESUME and self._probation is not None \
                and self._on_probation(y, now_s):
            return
        try:
            if verdict == RESUME or applied == BACK:
                # Bumpless resume: start from the pressure that is applied now (the safe one
                # after the watchdog; what the applier reports after a freeze).
                start_pa = SAFE_PRESSURE_PA
                if applied == BACK:
                    # The steps before the loss was seen (a report or two) integrated
                    # against an applier that did not follow: start afresh, as after the
                    # watchdog, from the pressure the applier holds.
                    self._controller.reset()
                    start_pa = min(max(self.applied.applied_pa() or 0.0, 0.0),
                                   self._params.max_pressure_pa)
                self._controller.track(start_pa, y, self._reference)
                if verdict == RESUME:
                    self.get_logger().info('plausible angles are back: control resumed')
            command_pa = float(self._controller.update(y, self._reference, dt_s))
            if not math.isfinite(command_pa):
                raise ArithmeticError(f'command {command_pa!r} Pa')
        except Exception as exc:  # noqa: BLE001 - whatever failed, the actuator goes safe
            sup.step_failed(f'{type(exc).__name__}: {exc}')
            self.get_logger().error(f'{sup.reason}: command set to the safe pressure '
                                    f'{SAFE_PRESSURE_PA:g} Pa', throttle_duration_sec=THROTTLE_S)
            self._go_safe()
            return
        start = (verdict != STEP_VERDICT or applied == BACK) and self.applied.reporting()
        if start:
            # A start: hold this first command until an applier is known to apply it.
            self._probation = [command_pa, None]
        self._publish(command_pa)
        if start:
            self._report_now()
        sup.step_done()
        self.rest.add(t_s, self._reference, self._last_command, y)

    def _on_probation(self, y: float, now_s: float) -> bool:
        """While the first command after a start is not known to be applied: hold it (True).

        Once every applier that reports has held it for the settling time, the
        controller starts from that true pair (track) and steps again (False).
        """
        command_pa, since_s = self._probation
        if self.applied.holds(command_pa, now_s):
            since_s = now_s if since_s is None else since_s
            if now_s - since_s >= self.applied.settle_s:
                self._controller.track(command_pa, y, self._reference)
                self._probation = None
                self._report_now()
                return False
        else:
            since_s = None
        self._probation = [command_pa, since_s]
        self._publish(command_pa)
        return True

    def _log_period(self, message):
        if message:
            # One severity per call site: rclpy refuses a call site whose severity changes.
            if self.timing.watch.outside:
                self.get_logger().warning(message)
            else:
                self.get_logger().info(message)

    def _check(self):
        event = self.supervisor.check(self._now_s())
        if event is not None:
            self.get_logger().warning(event.message)
            self._go_safe()

    def _go_safe(self):
        self._probation = None
        self._publish(SAFE_PRESSURE_PA)
        self.rest.interrupt()
        try:
            self._controller.reset()
        except Exception as exc:  # noqa: BLE001 - already safe; the next start is a resume
            self.get_logger().error(f'controller reset failed: {type(exc).__name__}: {exc}',
                                    throttle_duration_sec=THROTTLE_S)

    def on_shutdown(self):
        """Send 0 Pa as the last command (run_node calls it on SIGINT, SIGTERM or an error)."""
        self.supervisor.stop()
        # Sent at once (Fast DDS publishes synchronously); waiting for acknowledgements
        # would only add the reliable readers' heartbeat period to every stop.
        self._publish(SAFE_PRESSURE_PA)
        self.get_logger().info(f'stopping: command set to the safe pressure '
                               f'{SAFE_PRESSURE_PA:g} Pa')

    def _publish(self, pressure_pa: float):
        # Last line of defence: whatever the controller computed, the command
        # on the wire is finite and inside [0, the configured upper limit].
        pressure_pa = float(pressure_pa)
        if not math.isfinite(pressure_pa):
            pressure_pa = SAFE_PRESSURE_PA
        pressure_pa = min(max(pressure_pa, 0.0), self._params.max_pressure_pa)
        self._last_command = pressure_pa
        self._command_msg.data = pressure_pa   # one message, reused: no constructor per command
        self._pub.publish(self._command_msg)
        self.applied.commanded(pressure_pa, self._now_s())

    def _diagnostics(self):
        sup, timing, reference = self.supervisor, self.timing, self._reference
        level, message = sup.level(), sup.reason
        if level == 'OK' and timing.watch.outside:
            level, message = 'WARN', 'measured sample period outside the range of this controller'
        if level == 'OK' and self.applied.state != 'applied':
            level, message = 'WARN', f'control frozen: {self.applied.reason}'
        values = dict(state_values(self._controller), reference_rad=reference,
                      last_command_pa=self._last_command,
                      rejected_references=self.rejected_references, **sup.values(),
                      **timing.values(self._values['sample_period_s']),
                      **self.applied.values(self._now_s()),
                      first_command_held=self._probation is not None,
                      **robustness_values(self.rest, self._controller))
        if self._grasp_mode is not None:
            values.update(self._grasp_mode.values())
        return level, message, values


def main(args=None):
    return run_node(ControllerNode, 'ros2 run operator_controller controller', SUMMARY, SPECS,
                    args)


if __name__ == '__main__':
    sys.exit(main())
