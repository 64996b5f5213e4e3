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

"""The real `regulator` executable on a pseudo-terminal: the bytes on the wire.

A fake firmware (conftest.py) answers the line protocol on the master side
of a pty; the regulator process opens the slave as its serial port. The
expected counts are computed here from the ITV0010 default line (0-5 V over
0-100 kPa, 12-bit DAC over 0-5 V): counts = round(min(p, 60 kPa) / 100 kPa
* 4095), independently of calibration.py.
"""

import contextlib
import signal
import subprocess
import time

import pytest
import rclpy
from std_msgs.msg import Float64

from actuator_ros_utils.executables import resolve_executable
from actuator_drivers.calibration import RegulatorCalibration
from actuator_model.limits import NOMINAL_RATED_PRESSURE_PA
from testkit import stop_process
from actuator_ros_utils.qos import STATE_PUB_QOS, STATE_SUB_QOS
from actuator_ros_utils.topics import PRESSURE_CMD, PRESSURE_MEASURED, PRESSURE_OUT

pytestmark = pytest.mark.process

TIMEOUT_S = 0.5


#: The driver's default pressure limit: the nominal actuator's rated one (docs/safety.md).
CAP_PA = NOMINAL_RATED_PRESSURE_PA
CAL = RegulatorCalibration().replace(safety_cap_pa=CAP_PA)


def expected_counts(pressure_pa):
    if pressure_pa >= CAP_PA:
        return CAL.setpoint(CAP_PA).counts   # rounded down: never above the limit
    return round(max(pressure_pa, 0.0) / 100e3 * 4095)


@contextlib.contextmanager
def regulator_process(port, tmp_path):
    """Start the regulator on `port`; yield (process, output), output[0] its log at the end."""
    output = ['']
    with open(tmp_path / 'regulator.log', 'w+') as log:
        process = subprocess.Popen(
            [resolve_executable('actuator_drivers', 'regulator'), '--ros-args',
             '-p', 'backend:=serial', '-p', f'port:={port}', '-p', 'ack_timeout_s:=0.2',
             '-p', f'command_timeout_s:={TIMEOUT_S}', '-p', 'resend_period_s:=0.1'],
            stdout=log, stderr=subprocess.STDOUT)
        try:
            yield process, output
        finally:
            stop_process(process)
            log.seek(0)
            output[0] = log.read()
    assert 'Traceback' not in output[0], output[0]


def stop_and_check_zero(process, firmware, signum):
    """Send `signum`; the process exits 0 with 0 Pa as the last line on the wire; the delay."""
    signal_s = time.monotonic()
    process.send_signal(signum)
    assert process.wait(timeout=20.0) == 0
    assert firmware.received()[-1] == 'SET 0', firmware.received()[-5:]
    zero_s = min(t for t, line in firmware.timed() if t >= signal_s and line == 'SET 0')
    print(f'{signal.Signals(signum).name} -> 0 Pa on the wire in {zero_s - signal_s:.3f} s')


class Graph:
    """A helper node that commands the regulator and listens to what it reports."""

    def __init__(self, context, executor, spin_until):
        self.node = rclpy.create_node('regulator_process_helper', context=context)
        executor.add_node(self.node)
        self.spin_until = spin_until
        self.out, self.measured = [], []
        self.pub = self.node.create_publisher(Float64, PRESSURE_CMD, STATE_PUB_QOS)
        self.node.create_subscription(Float64, PRESSURE_OUT,
                                      lambda m: self.out.append(m.data), STATE_SUB_QOS)
        self.node.create_subscription(Float64, PRESSURE_MEASURED,
                                      lambda m: self.measured.append(m.data), STATE_SUB_QOS)

    def command_until(self, pressure_pa, condition, timeout_s=20.0):
        """Publish `pressure_pa` every 50 ms (best-effort subscriber) until `condition()`."""
        def sent():
            self.pub.publish(Float64(data=float(pressure_pa)))
            self.last_command_s = time.monotonic()
            return self.spin_until(condition, 0.05)
        return self.spin_until(sent, timeout_s)


def wire_shows(firmware, counts, after_s=0.0):
    return lambda: any(t >= after_s and line == f'SET {counts}' for t, line in firmware.timed())


def run_until_ready(firmware, process, graph):
    assert graph.spin_until(lambda: firmware.received()[:3] == ['HELLO', 'WDT 500', 'SET 0']
                            or process.poll() is not None, 30.0), firmware.received()
    assert process.poll() is None, 'regulator exited early'
    assert graph.spin_until(lambda: graph.pub.get_subscription_count() >= 1, 30.0)


def test_wire_follows_the_calibration_clamps_times_out_and_zeroes_on_sigint(
        ros_context, firmware, tmp_path):
    graph = Graph(*ros_context)
    with regulator_process(firmware.port, tmp_path) as (process, output):
        run_until_ready(firmware, process, graph)
        for pressure, counts in ((10e3, 410), (90e3, CAL.setpoint(CAP_PA).counts), (-5e3, 0),
                                 (12.5e3, 512)):
            assert counts == expected_counts(pressure)
            assert graph.command_until(pressure, wire_shows(firmware, counts)), \
                (pressure, firmware.received()[-5:])
        # What it sent (clamped to the limit) and what the firmware's ADC read back.
        sent_pa = CAL.setpoint(90e3).sent_pa
        assert sent_pa <= CAP_PA
        assert graph.spin_until(lambda: any(abs(p - sent_pa) < 1e-6 for p in graph.out), 5.0)
        measured_pa = 512 * 1023 // 4095 * 100e3 / 1023
        assert graph.spin_until(lambda: any(abs(p - measured_pa) < 1e-6
                                            for p in graph.measured), 5.0), graph.measured[-3:]

        # Commands stop: 0 Pa on the wire after command_timeout_s, re-sends until then.
        first_command_s = time.monotonic()
        held = f'SET {expected_counts(8e3)}'
        assert graph.command_until(8e3, wire_shows(firmware, expected_counts(8e3)))
        last_command_s = graph.last_command_s
        assert graph.spin_until(wire_shows(firmware, 0, after_s=last_command_s), 10.0)
        zero_s = min(t for t, line in firmware.timed() if t >= last_command_s
                     and line == 'SET 0')
        reaction_s = zero_s - last_command_s
        print(f'command timeout {TIMEOUT_S} s: 0 Pa on the wire {reaction_s:.3f} s after the '
              'last command')
        assert TIMEOUT_S - 0.05 <= reaction_s <= TIMEOUT_S + 1.0
        # Until the new command lands, the previous set point may still be re-sent (a
        # best-effort command can be late on a loaded machine); from its first line on the
        # wire to the 0 Pa, only re-sends of it.
        held_s = min(t for t, line in firmware.timed() if t >= first_command_s and line == held)
        between = [line for t, line in firmware.timed() if held_s <= t < zero_s]
        assert between and set(between) == {held}, between

        # Resume, then SIGINT: the last line on the wire is 0 Pa.
        assert graph.command_until(11e3, wire_shows(firmware, expected_counts(11e3)))
        stop_and_check_zero(process, firmware, signal.SIGINT)
    assert output[0].count('falling to 0 Pa') == 1, output[0]  # the timeout is said once
    assert f'clamped to {CAP_PA:.6g} Pa' in output[0]


def test_sigterm_zeroes_the_wire(ros_context, firmware, tmp_path):
    graph = Graph(*ros_context)
    with regulator_process(firmware.port, tmp_path) as (process, output):
        run_until_ready(firmware, process, graph)
        assert graph.command_until(45e3, wire_shows(firmware, expected_counts(45e3)))
        stop_and_check_zero(process, firmware, signal.SIGTERM)
    assert 'shut down: 0 Pa sent' in output[0]
