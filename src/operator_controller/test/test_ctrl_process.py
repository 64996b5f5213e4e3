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

"""The real executables, as a user starts them: --help, start-up errors, shipped YAMLs, faults.

Fault tests over a real controller process: stopped by SIGINT or
SIGTERM it sends 0 Pa; absurd angles never leave a command standing; a
controller started (or restarted) after the reference was latched gets it
and does not start with a watchdog 0 Pa before its first angle.
"""

import os
import pathlib
import signal
import subprocess
import threading
import time

import pytest
from std_msgs.msg import Float64

from actuator_ros_utils.executables import resolve_executable
from testkit import stop_process, stopped_cleanly

# The peers in these tests are user code with default QoS (reliable, volatile, depth 10).
DEFAULT_QOS = 10

CONFIG = pathlib.Path(__file__).resolve().parent.parent / 'config'


def _exe(name):
    return resolve_executable('operator_controller', name)


@pytest.mark.process
@pytest.mark.parametrize('name, text', [('controller', 'watchdog_timeout_s')])
def test_help_exits_zero_without_ros(name, text):
    done = subprocess.run([_exe(name), '--help'], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert text in done.stdout


@pytest.mark.process
def test_bad_yaml_value_exits_with_a_reason(tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('controller:\n  ros__parameters:\n    k_ratio: 0.5\n')
    done = subprocess.run([_exe('controller'), '--ros-args', '--params-file', str(bad)],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and 'k_ratio must be > 0.5' in done.stderr, done.stderr


def _write(path, text):
    path.write_text(text)
    return str(path)


# Each start-up error a user can make: ROS arguments after --ros-args (tmp is tmp_path).
STARTUP_ERRORS = {
    'yaml syntax error': lambda tmp: ['--params-file', _write(tmp / 'a.yaml', 'controller: [1\n')],
    'params file not a mapping': lambda tmp: ['--params-file', _write(tmp / 'b.yaml', '- 1\n')],
    'missing params file': lambda tmp: ['--params-file', str(tmp / 'missing.yaml')],
    'empty -p value': lambda tmp: ['-p', 'mode:='],
    'unknown ros argument': lambda tmp: ['--nonsense'],
    'broken actuator_yaml': lambda tmp: ['-p', 'actuator_yaml:=' + _write(tmp / 'c.yaml', '{{{')],
}


@pytest.mark.process
@pytest.mark.parametrize('case', sorted(STARTUP_ERRORS))
def test_startup_error_is_one_line_and_exit_code_2(tmp_path, case):
    args = STARTUP_ERRORS[case](tmp_path)
    done = subprocess.run([_exe('controller'), '--ros-args', *args], capture_output=True,
                          text=True, timeout=60)
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2, (case, done.returncode, done.stderr)
    assert len(lines) == 1 and 'Traceback' not in done.stderr, done.stderr
    assert lines[0].startswith('ros2 run operator_controller controller: ')


@pytest.mark.process
@pytest.mark.parametrize('config', ['operator.yaml', 'baseline_pi.yaml'])
def test_node_process_answers_angles_with_bounded_commands(ros_context, config):
    import rclpy
    context, executor, spin_until = ros_context
    proc = subprocess.Popen([_exe('controller'), '--ros-args', '--params-file',
                             str(CONFIG / config), '-p', 'reference:=3.0'],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            env=dict(os.environ))
    try:
        peer = rclpy.create_node('ctrl_process_peer', context=context)
        executor.add_node(peer)
        commands = []
        peer.create_subscription(Float64, 'actuator/pressure_cmd',
                                 lambda msg: commands.append(msg.data), DEFAULT_QOS)
        angle = peer.create_publisher(Float64, 'actuator/angle', DEFAULT_QOS)
        assert spin_until(lambda: angle.get_subscription_count() > 0, 30.0), 'node not found'

        def publish_and_wait():
            angle.publish(Float64(data=0.2))
            return bool(commands) and max(commands) > 1000.0
        # The first commands may be 0 Pa: the controller holds 0 Pa until it sees its
        # commands reach a subscriber (docs/safety.md, "commands applied").
        assert spin_until(publish_and_wait, 20.0), commands[-5:]
        assert all(0.0 <= c <= 60e3 for c in commands)
    finally:
        stop_process(proc)
    assert proc.returncode in (0, -15), proc.stdout.read() if proc.stdout else ''


class _Wire:
    """The test's side: a runner-like reference publisher, angles, commands, diagnostics.

    Commands are received best effort, as the plant (STATE_SUB_QOS) receives them.
    """

    def __init__(self, context, executor, spin_until):
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray

        from actuator_ros_utils.qos import REFERENCE_PUB_QOS, STATE_SUB_QOS
        self.spin_until = spin_until
        self.node = rclpy.create_node('ctrl_fault_peer', context=context)
        executor.add_node(self.node)
        self.commands = []  # (arrival time [s, monotonic], pressure [Pa])
        self.status = {}
        self.node.create_subscription(Float64, 'actuator/pressure_cmd', self._on_command,
                                      STATE_SUB_QOS)
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics,
                                      DEFAULT_QOS)
        self.angle = self.node.create_publisher(Float64, 'actuator/angle', DEFAULT_QOS)
        self.reference = self.node.create_publisher(Float64, 'actuator/angle_ref',
                                                    REFERENCE_PUB_QOS)

    def _on_command(self, msg):
        self.commands.append((time.monotonic(), msg.data))

    def _on_diagnostics(self, msg):
        for status in msg.status:
            if status.name.endswith('controller: control loop'):
                self.status = {kv.key: kv.value for kv in status.values}

    @staticmethod
    def _read(stream, lines):
        for line in stream:
            lines.append(line)

    def pressures(self):
        return [p for _, p in self.commands]

    def start(self, *args):
        proc = subprocess.Popen([_exe('controller'), '--ros-args', *args],
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                env=dict(os.environ))
        self.log = []  # the process's log lines so far, read while it runs
        threading.Thread(target=self._read, args=(proc.stdout, self.log), daemon=True).start()
        matched = self.spin_until(lambda: self.angle.get_subscription_count() > 0 and
                                  self.node.count_publishers('actuator/pressure_cmd') > 0, 30.0)
        if not matched:
            stop_process(proc)
            pytest.fail('controller process not discovered: ' + ''.join(self.log))
        return proc

    def feed(self, value_of, until, timeout_s, period_s=0.1):
        """Publish value_of(k) every period_s (a camera) until until() holds; last send time."""
        state = {'k': 0, 'next': time.monotonic(), 'sent': None}

        def step():
            if until():
                return True
            now = time.monotonic()
            if now >= state['next']:
                self.angle.publish(Float64(data=float(value_of(state['k']))))
                state['k'] += 1
                state['sent'], state['next'] = now, now + period_s
            return False
        assert self.spin_until(step, timeout_s), f'timed out; commands {self.pressures()[-5:]}'
        return state['k'], state['sent']


@pytest.mark.process
def test_latched_reference_no_start_dip_and_zero_pressure_on_sigint_and_sigterm(ros_context):
    """A late-started, then a restarted, controller; each stopped by a signal."""
    wire = _Wire(*ros_context)
    wire.reference.publish(Float64(data=3.0))  # the runner latches it before any controller
    for sig in (signal.SIGINT, signal.SIGTERM):
        proc = wire.start()
        try:
            # Before its first angle a controller sends nothing: no watchdog 0 Pa during
            # discovery (it waits startup_grace_s, 10 s by default). Diagnostics come at 1 Hz,
            # so by then the process has run for longer than watchdog_timeout_s (0.5 s).
            got_reference = wire.spin_until(lambda: wire.status.get('reference_rad') == '3', 20.0)
            early = [line for line in wire.log if 'safe pressure' in line or 'watchdog' in line]
            assert wire.commands == [] and early == [], (wire.commands, early)
            assert got_reference, f'latched reference not taken: {wire.status}'
            assert wire.status['state'] == 'waiting'
            # The first command after the first angle is the controller's (3 rad from 0 rad).
            wire.feed(lambda k: 0.0, lambda: len(wire.commands) >= 3, 20.0)
            assert all(p > 1000.0 for p in wire.pressures()), wire.pressures()
            assert wire.status.get('watchdog_trips', '0') == '0'
            # Stopped by a signal while commanding: 0 Pa on the wire within a bounded time.
            sent_s = time.monotonic()
            proc.send_signal(sig)
            assert wire.spin_until(lambda: wire.pressures()[-1] == 0.0, 10.0), wire.pressures()
            delay_s = wire.commands[-1][0] - sent_s
            print(f'{signal.Signals(sig).name} -> 0 Pa on the wire after {delay_s * 1e3:.0f} ms')
            assert delay_s < 5.0
            code = proc.wait(timeout=10.0)
            assert stopped_cleanly(code, ''.join(wire.log)), (code, ''.join(wire.log))
        finally:
            stop_process(proc)
        output = ''.join(wire.log)
        assert 'watchdog' not in output and 'stopping: command set to the safe pressure' in output
        wire.commands.clear()
        wire.status = {}


@pytest.mark.process
def test_absurd_angles_never_hold_a_command(ros_context):
    wire = _Wire(*ros_context)
    proc = wire.start('-p', 'reference:=3.0')
    try:
        # The loop runs once the controller sees this subscriber matched: until then it
        # sends 0 Pa (commands not applied), on a loaded machine for more than 3 samples.
        good, _ = wire.feed(lambda k: 0.5,
                            lambda: wire.commands and wire.pressures()[-1] > 1000.0, 20.0)
        assert wire.pressures()[-1] > 1000.0, wire.pressures()
        held = len(wire.commands)
        # One command answers each angle (none comes before the first): the answers to the
        # last plausible angles may still be on their way on a loaded machine.
        in_flight = max(good - held, 0)
        last_good_s = time.monotonic()
        absurd = (1e307, -1e307, -1e10)
        sent, _ = wire.feed(lambda k: absurd[k % 3], lambda: wire.pressures()[-1] == 0.0, 10.0)
        delay_s = wire.commands[-1][0] - last_good_s
        print(f'last plausible angle -> 0 Pa on the wire after {delay_s * 1e3:.0f} ms '
              f'({sent} absurd angles meanwhile)')
        # Nothing but the watchdog's 0 Pa answered them: no held, no absurd command; before
        # it only the answers to plausible angles that were on their way.
        tail = wire.pressures()[held:]
        assert tail[-1:] == [0.0] and len(tail) - 1 <= in_flight, (tail, in_flight)
        assert all(p > 1000.0 for p in tail[:-1]), tail
        assert sent >= 3 and delay_s < 5.0
        assert wire.spin_until(lambda: int(wire.status.get('angles_rejected_implausible', 0))
                               >= 3, 5.0), wire.status
        assert int(wire.status['angles_rejected_implausible']) <= sent
        assert wire.status['control_step_failures'] == '0'
    finally:
        stop_process(proc)
