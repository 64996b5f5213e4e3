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

"""The closed loop on the plant's simulation time: plant, estimator, controller as processes.

A workspace test: it runs the executables of three packages (plant_sim,
angle_estimator, operator_controller), which no single package may
depend on for its tests without a cycle.
"""

import math
import subprocess
import sys

import pytest
from std_msgs.msg import Float64

from actuator_ros_utils.executables import resolve_executable
import testkit
from testkit import stop_process

# The probe is user code with default QoS (reliable, volatile, depth 10).
DEFAULT_QOS = 10

pytestmark = pytest.mark.process


def test_closed_loop_runs_on_the_plants_simulation_time(ros_context, tmp_path):
    """The graph: plant (publish_clock, half real time) + estimator + controller (use_sim_time).

    The loop tracks a step on simulated time; the controller measures its
    sample period on that time (0.1 s of a 10 Hz camera; on the wall clock it
    would see 0.2 s and warn); its watchdog (on the steady clock, by design:
    a paused clock must not hold a pressure) does not trip while the clock
    runs; nor does the plant's command timeout. Slower than real time, so
    that a loaded machine's stalls weigh half in simulated time.
    """
    import os
    import time

    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rosgraph_msgs.msg import Clock
    context, executor, spin_until = ros_context
    reference = 2.0
    commands = {
        'plant': [resolve_executable('plant_sim', 'plant'), '--ros-args',
                  '-p', 'publish_clock:=true', '-p', 'real_time_factor:=0.5'],
        'estimator': [resolve_executable('angle_estimator', 'estimator'), '--ros-args',
                      '-p', 'use_sim_time:=true'],
        'controller': [resolve_executable('operator_controller', 'controller'), '--ros-args',
                       '-p', 'use_sim_time:=true', '-p', f'reference:={reference}'],
    }
    logs = {name: open(tmp_path / f'{name}.log', 'w+') for name in commands}
    processes = {}
    try:
        node = rclpy.create_node('sim_time_probe', context=context, parameter_overrides=[
            rclpy.parameter.Parameter('use_sim_time', value=True)])
        executor.add_node(node)
        angles, pressure_cmds, clocks, periods, plant_reports = [], [], [], [], []
        node.create_subscription(Float64, 'plant/angle_true', lambda m: angles.append(
            (node.get_clock().now().nanoseconds * 1e-9, m.data)), DEFAULT_QOS)
        node.create_subscription(Float64, 'actuator/pressure_cmd', lambda m: pressure_cmds.append(
            (node.get_clock().now().nanoseconds * 1e-9, m.data)), DEFAULT_QOS)
        node.create_subscription(Clock, '/clock', lambda m: clocks.append(
            (time.monotonic(), m.clock.sec + m.clock.nanosec * 1e-9)), DEFAULT_QOS)

        def on_diagnostics(array):
            for status in array.status:
                values = {kv.key: kv.value for kv in status.values}
                if status.name.startswith('/controller') and 'measured_sample_period_s' in values:
                    periods.append(values['measured_sample_period_s'])
                if status.name.endswith('simulated plant'):
                    age = float(values['command_age_s'])
                    plant_reports.append((node.get_clock().now().nanoseconds * 1e-9,
                                          max(float(values['command_interval_max_s']),
                                              age if math.isfinite(age) else 0.0)))
        node.create_subscription(DiagnosticArray, '/diagnostics', on_diagnostics, DEFAULT_QOS)
        def launch(name):
            processes[name] = subprocess.Popen(commands[name], stdout=logs[name],
                                               stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
        # The clock starts with the plant: start it once the others are there, so that
        # simulated time does not run while they are still being discovered.
        launch('estimator')
        launch('controller')
        assert spin_until(lambda: node.count_subscribers('camera/image_raw') >= 1
                          and node.count_publishers('actuator/pressure_cmd') >= 1, 30.0)
        launch('plant')

        def tracking():
            recent = [a for t, a in angles if t > angles[-1][0] - 1.0] if angles else []
            return len(recent) >= 8 and all(abs(a - reference) < 0.05 * reference
                                            for a in recent)
        assert spin_until(lambda: tracking() or any(p.poll() is not None
                                                    for p in processes.values()), 60.0), \
            f'no tracking; last angles {angles[-5:]}'
        dead = [name for name, p in processes.items() if p.poll() is not None]
        assert not dead, f'{dead} exited early: ' + ''.join(
            open(logs[name].name).read() for name in dead)
        tracked, logged = len(pressure_cmds), os.path.getsize(logs['plant'].name)
        tracked_at_s = angles[-1][0]
        # Simulated time: the probe's clock is the plant's, far from the wall clock.
        # (Seconds since the plant started, not since 1970: a stalled probe may read its
        # clock a little behind the last /clock message, never 1e9 s.)
        assert 0 < clocks[-1][1] < 1e6 and abs(angles[-1][0] - clocks[-1][1]) < 5.0
        # Half real time: never faster (a step of slack per window); about that fast in some
        # window of 1.5 s of simulated time (late ticks slow it down on a loaded machine:
        # then a later window, within 60 s).
        speeds = []

        def window():
            sim_at, wall_at = clocks[-1][1], clocks[-1][0]
            assert spin_until(lambda: clocks[-1][1] > sim_at + 1.5, 20.0)
            speeds.append((clocks[-1][1] - sim_at) / (clocks[-1][0] - wall_at))
            return speeds[-1] > 0.3
        assert testkit.wait_for(window, 60.0), f'{speeds} x real time'
        assert max(speeds) < 0.52, f'{speeds} x real time'
        assert spin_until(lambda: len(periods) >= 2, 20.0)
        # A machine stall longer than a timeout trips a safe state by design (the
        # controller's watchdog, the plant's command timeout; their logs say so, checked
        # below); then the loop must come back to tracking.
        lost = None if tracking() else angles[-5:]
        if lost:
            assert spin_until(tracking, 60.0), f'lost tracking for good: {lost} .. {angles[-5:]}'
        # The controller's sample period is measured on simulated time.
        assert abs(float(periods[-1]) - 0.1) < 0.02, periods
        fell_to_zero = min(v for _, v in pressure_cmds[tracked:]) <= 0.0
        # The longest the commands stopped once the loop ran, in simulated time, as the
        # test saw them arrive.
        since = [t for t, _ in pressure_cmds[tracked:]]
        command_gap_s = testkit.longest_gap_s(since)
        # The plant's own account: the longest it went without applying a command (or the
        # age of its last one), from its reports since then and one that arrives after now.
        reports = len(plant_reports)
        assert spin_until(lambda: len(plant_reports) > reports, 10.0)
        applied_gap_s = max((gap for t, gap in plant_reports if t >= tracked_at_s), default=0.0)
    finally:
        # What the logs held when the test began to stop the graph: the controller goes
        # first, and on a loaded machine the plant may then wait its 0.5 s timeout (1 s of
        # wall time at half real time) before its own stop comes. That trip is the
        # teardown's, not the loop's (seen: it tripped while the plant's longest interval
        # between applied commands had been 0.111 s).
        stop_at = {name: os.path.getsize(log.name) for name, log in logs.items()}
        for process in processes.values():
            stop_process(process)
    output = {}
    for name, log in logs.items():
        log.seek(0)
        output[name] = log.read()
        log.close()
    for name, process in processes.items():
        assert process.returncode == 0 and 'Traceback' not in output[name], output[name]
    # The plant's timeout did not trip once the loop ran (a start-up one may, on a loaded
    # machine, while the estimator is not keeping up yet), nor did the controller fall to
    # 0 Pa or the loop lose its tracking -- unless the node that tripped logged the stall it
    # measured (its watchdog or command timeout: the machine, not the loop).
    watchdog = 'no plausible angle for' in output['controller'][:stop_at['controller']]
    timed_out = 'no pressure command' in output['plant'][logged:stop_at['plant']]
    # Or the commands stopped for most of the plant's 0.5 s timeout (less one 0.1 s
    # period) where the test received them too: a starved controller, which its own
    # watchdog need not see (seen once beside two CPU-bound processes, the watchdog silent).
    starved = command_gap_s >= 0.5 - 0.1
    # Or they stopped that long where the plant applies them, while the test got them:
    # late or lost on the way to the plant's best-effort subscription (seen beside two
    # CPU-bound processes: the test's largest gap 0.12 s). The timeout then did its job;
    # it is a defect only when it trips on commands that the plant applied in time.
    not_applied = applied_gap_s >= 0.5 - 0.1
    assert not timed_out or watchdog or starved or not_applied, (
        f'timed out; largest command gap {command_gap_s:.3f} s at the test, '
        f'{applied_gap_s:.3f} s at the plant', output['plant'])
    if timed_out and not_applied and not (watchdog or starved):
        print(f'the plant went {applied_gap_s:.3f} s without applying a command while the '
              f'test received them at most {command_gap_s:.3f} s apart', file=sys.stderr)
    assert not fell_to_zero or watchdog, ('the controller fell to 0 Pa', output['controller'])
    assert not lost or watchdog or timed_out, (f'lost tracking: {lost}', output)
    print(f'closed loop on simulated time: tracked {reference} rad at {speeds[-1]:.2f}x real '
          'time, '
          f'controller period {periods[-1]} s, {len(pressure_cmds)} commands, '
          f'{len(angles)} angles, '
          f'{clocks[-1][1]:.2f} s simulated', file=sys.stderr)
