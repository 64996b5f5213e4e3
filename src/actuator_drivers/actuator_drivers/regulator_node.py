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

"""`ros2 run actuator_drivers regulator`: actuator/pressure_cmd [Pa] -> the pressure regulator.

Glue only. Each command is clamped to [0, min(safety cap, rated range)],
mapped to the regulator's input signal and DAC counts (calibration.py) and
sent through a backend (backends.py: `serial` to a microcontroller with a
DAC, `dry_run`, or a lab's own). Publishes what it sent on
actuator/pressure_out [Pa] and, when the backend reads a sensor,
actuator/pressure_measured [Pa]. Falls to 0 Pa when commands stop
(command_timeout_s), on shutdown (SIGINT, SIGTERM) and on any backend
error, and says so once; a failed backend is reopened with back-off.
Time is the steady clock: a paused simulation clock must not hold a pressure.
"""

import sys
import time

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from std_msgs.msg import Float64

from actuator_ros_utils.diagnostics import DiagnosticsPublisher
from actuator_ros_utils.node_main import run_node
from actuator_ros_utils.parameters import declare_parameters
from actuator_ros_utils.qos import STATE_PUB_QOS, STATE_SUB_QOS
from actuator_ros_utils.topics import PRESSURE_CMD, PRESSURE_MEASURED, PRESSURE_OUT

from .backends import BackendError, make_backend
from .backoff import Backoff
from .regulator import SPECS, RegulatorLogic, build_regulator_config

SUMMARY = (f'Pressure regulator driver: {PRESSURE_CMD} [Pa] -> clamp -> calibration -> '
           f'backend (serial DAC or dry_run); publishes {PRESSURE_OUT} and '
           f'{PRESSURE_MEASURED} [Pa]; 0 Pa on timeout, shutdown and backend errors.')
THROTTLE_S = 2.0


class RegulatorNode(Node):
    """Holds the RegulatorLogic and a backend (composition); sends, publishes, recovers."""

    def __init__(self, **kwargs):
        super().__init__('regulator', **kwargs)
        self._config = config = build_regulator_config(declare_parameters(self, SPECS))
        cal = config.calibration
        self._logic = RegulatorLogic(cal, config.command_timeout_s, config.resend_period_s)
        self._backend = make_backend(config.backend, config.options, cal, self._log_backend)
        self._retry = Backoff(config.retry)
        self._connected = False
        self._fault = ''
        self._stopped = False
        self._measured_pa = float('nan')
        self._out_pub = self.create_publisher(Float64, PRESSURE_OUT, STATE_PUB_QOS)
        self._measured_pub = self.create_publisher(Float64, PRESSURE_MEASURED, STATE_PUB_QOS)
        self.create_subscription(Float64, PRESSURE_CMD, self._on_command, STATE_SUB_QOS)
        self.create_timer(config.tick_s, self._on_tick,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self._diagnostics = DiagnosticsPublisher(
            self, 'regulator', self._fill, hardware_id=f'{config.backend}:{config.options.port}')
        self.get_logger().info(
            f'backend {config.backend}; commands clamped to [0, {cal.max_pressure_pa:g}] Pa; '
            f'{cal.signal_offset:g} {cal.signal_unit} + {cal.signal_gain_per_pa:g} '
            f'{cal.signal_unit}/Pa; {cal.dac_bits}-bit DAC over [{cal.dac_signal_at_zero:g}, '
            f'{cal.dac_signal_at_full_scale:g}] {cal.signal_unit}; 0 Pa after '
            f'{config.command_timeout_s:g} s without a command')
        self._connect(time.monotonic())

    def _log_backend(self, text: str) -> None:
        self.get_logger().info(text, throttle_duration_sec=1.0)

    def _connect(self, now_s: float) -> None:
        try:
            self._backend.open()
        except BackendError as exc:
            delay = self._retry.failed(now_s)
            self._set_fault(f'{exc}; retrying in {delay:.3g} s')
            return
        self._retry.succeeded()
        self._connected = True
        if self._fault:
            self.get_logger().info(f'backend {self._backend.name} back; it was: {self._fault}')
        self._fault = ''
        self._logic.mark_sent(now_s)  # open() wrote 0 counts

    def _set_fault(self, reason: str) -> None:
        if not self._fault:  # say it once per fault, not once per retry
            self.get_logger().error(f'backend {self._backend.name}: {reason}; output is 0 Pa')
        self._fault = reason
        self._logic.force_zero()
        self._publish(self._logic.current.sent_pa, None)

    def _send(self, action, now_s: float) -> None:
        if not self._connected or self._stopped:
            return
        try:
            measured = self._backend.send(action.setpoint)
        except BackendError as exc:
            self._connected = False
            self._logic.force_zero()
            try:  # the link may still carry a last 0; the firmware watchdog covers the rest
                self._backend.send(self._logic.current)
            except BackendError:
                pass
            self._backend.close()
            delay = self._retry.failed(now_s)
            self._set_fault(f'{exc}; reopening in {delay:.3g} s')
            return
        self._logic.mark_sent(now_s)
        self._publish(action.setpoint.sent_pa, measured)

    def _publish(self, sent_pa: float, measured_pa) -> None:
        self._out_pub.publish(Float64(data=float(sent_pa)))
        if measured_pa is not None:
            self._measured_pa = float(measured_pa)
            self._measured_pub.publish(Float64(data=self._measured_pa))

    def _on_command(self, msg: Float64) -> None:
        now = time.monotonic()
        action = self._logic.command(msg.data, now)
        log = self.get_logger()
        if action is None:
            log.warning(f'ignoring non-finite pressure command {msg.data!r}',
                        throttle_duration_sec=THROTTLE_S)
            return
        if action.event == 'resumed':
            log.info('pressure commands resumed')
        if action.setpoint.clamped:
            log.warning(f'pressure command {msg.data:.6g} Pa clamped to '
                        f'{action.setpoint.pressure_pa:.6g} Pa', throttle_duration_sec=THROTTLE_S)
        self._send(action, now)

    def _on_tick(self) -> None:
        now = time.monotonic()
        if not self._connected and not self._stopped and self._retry.due(now):
            self._connect(now)
        action = self._logic.tick(now)
        if action is None:
            return
        if action.event == 'timeout':
            self.get_logger().warning(
                f'no {PRESSURE_CMD} for {self._config.command_timeout_s:g} s: falling to 0 Pa')
        self._send(action, now)

    def on_shutdown(self) -> None:
        """0 Pa on the wire and on actuator/pressure_out (run_node calls it on SIGINT/SIGTERM)."""
        self._go_safe(publish=True)
        self.get_logger().info('shut down: 0 Pa sent')

    def _go_safe(self, publish: bool) -> None:
        if self._stopped:
            return
        self._logic.force_zero()
        if self._connected:
            try:
                self._backend.send(self._logic.current)
            except BackendError as exc:
                self.get_logger().error(f'could not send 0 Pa at shutdown: {exc}')
        self._stopped = True
        self._backend.close()
        self._connected = False
        if publish:
            self._publish(self._logic.current.sent_pa, None)

    def _fill(self):
        sp = self._logic.current
        level, message = 'OK', 'sending'
        if self._fault:
            level, message = 'ERROR', f'backend fault, 0 Pa: {self._fault}'
        elif self._logic.timed_out:
            level, message = 'WARN', f'no {PRESSURE_CMD}: holding 0 Pa'
        return level, message, {
            'backend': self._backend.name, 'setpoint_pa': sp.pressure_pa,
            'sent_pa': sp.sent_pa, f'signal_{self._config.calibration.signal_unit}': sp.signal,
            'counts': sp.counts, 'measured_pa': self._measured_pa,
            'clamped commands': self._logic.clamped, 'ignored commands': self._logic.ignored}

    def destroy_node(self):
        self._go_safe(publish=False)  # also when run_node could not call on_shutdown
        return super().destroy_node()


def main(args=None):
    return run_node(RegulatorNode, 'ros2 run actuator_drivers regulator', SUMMARY, SPECS, args)


if __name__ == '__main__':
    sys.exit(main())
