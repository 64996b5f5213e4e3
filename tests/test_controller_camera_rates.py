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

"""One controller config at 10, 30 and 80 Hz camera rates: the 3.0 rad step settles.

A workspace test: it runs the executables of plant_sim and operator_controller,
which may not depend on each other. Three loops run side by side, one per
namespace: a plant at camera_rate_hz 10, 30 or 80 and a controller with
its defaults (sample_period_s 0.1 s) fed the plant's true angle at the
camera rate. The controller must take its period from the angle samples;
with the period fixed at 0.1 s the 30 Hz loop overshot 25 % and never
settled (100 Hz: 15 %, 0.45 rad off after 3 s).

Bounds: the default loop (the paper's, docs/controller.md section 0) settles the
3 rad step from rest in 0.97-1.57 s headless at 10 Hz (frame -> command latency
5-80 ms, no overshoot; 2026-12-21); over DDS on a loaded machine the command
latency grows, so the test asks that the step settle within SETTLE_BOUND_S,
with less than 5 % overshoot. A rate whose angles or commands stalled during the
step (one interval longer than their median by STALL_NOT_JUDGED_S) is printed, not
judged, as in the staircase and restart tests: a loaded machine
that holds the loop in a transient makes it overshoot (21 % once at 10 Hz beside
two CPU-bound processes, where headless runs overshoot 0 %); the test xfails if
every rate stalled.
"""

import math
import os
import statistics
import subprocess
import sys
import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from std_msgs.msg import Float64

from actuator_ros_utils.executables import resolve_executable
from testkit import longest_gap_s, stop_process
from actuator_ros_utils.qos import REFERENCE_PUB_QOS, STATE_SUB_QOS
from plant_sim.metrics import step_metrics

pytestmark = pytest.mark.process

#: Inside the default loop's valid periods (10-125 ms, parameters.VALID_PERIOD_RANGE_S).
RATES_HZ = (10.0, 30.0, 80.0)
STEP_RAD = 3.0
#: Set for an earlier default, which settled 0 -> 3 rad in 2.44-2.52 s headless at 10 Hz;
#: the present one takes at most 1.57 s (module doc). Kept: over DDS the step lands
#: anywhere in a camera period and hops add latency.
SETTLE_BOUND_S = 2.52 + 3 * 0.1 + 0.15
#: A loop whose angles or commands once stood still this much longer than their usual
#: interval during its step is not judged (module doc): one 10 Hz camera period [s].
STALL_NOT_JUDGED_S = 0.1
RECORD_S = 5.0


def _commands(namespace, rate_hz):
    ns = ['-r', f'__ns:={namespace}']
    return {
        # Small frames: nobody looks at them here, and three renderers share two cores.
        'plant': [resolve_executable('plant_sim', 'plant'), '--ros-args', *ns,
                  '-p', f'camera_rate_hz:={rate_hz}', '-p', 'width_px:=64', '-p', 'height_px:=48'],
        'controller': [resolve_executable('operator_controller', 'controller'), '--ros-args',
                       *ns, '-r', 'actuator/angle:=plant/angle_true'],
    }


class _Loop:
    """The test's view of one namespace: true angles, commands, controller diagnostics."""

    def __init__(self, node, namespace, rate_hz):
        self.namespace, self.rate_hz = namespace, rate_hz
        self.angles, self.commands, self.status = [], [], {}
        node.create_subscription(Float64, f'{namespace}/plant/angle_true', lambda m: self.angles
                                 .append((time.monotonic(), m.data)), STATE_SUB_QOS)
        node.create_subscription(Float64, f'{namespace}/actuator/pressure_cmd',
                                 lambda m: self.commands.append((time.monotonic(), m.data)),
                                 STATE_SUB_QOS)
        node.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics, 10)
        self.reference = node.create_publisher(Float64, f'{namespace}/actuator/angle_ref',
                                               REFERENCE_PUB_QOS)

    def _on_diagnostics(self, msg):
        for status in msg.status:
            if status.name == f'{self.namespace}/controller: control loop':
                self.status = {kv.key: kv.value for kv in status.values}

    def metrics(self, step_s):
        t, y = np.array(self.angles).T
        keep = (t >= step_s) & (t <= step_s + RECORD_S)
        return step_metrics(t[keep] - step_s, y[keep], STEP_RAD)


def _longest_hold_s(times_s, step_s: float) -> float:
    """Return how much longer than its median interval a stream once stood still [s].

    The longest interval between consecutive arrivals from the last one before the step
    to RECORD_S after it, less the median interval of the whole record.
    """
    t = np.sort(np.asarray(times_s, dtype=float))
    if t.size < 3:
        return math.inf
    first = max(int(np.searchsorted(t, step_s, side='right')) - 1, 0)
    window = t[first:int(np.searchsorted(t, step_s + RECORD_S, side='right'))]
    return longest_gap_s(window) - float(np.median(np.diff(t))) if window.size > 1 else math.inf


def test_the_step_settles_at_10_30_and_80_hz_with_one_config(ros_context, tmp_path):
    import rclpy
    context, executor, spin_until = ros_context
    node = rclpy.create_node('camera_rate_probe', context=context)
    executor.add_node(node)
    loops = {rate: _Loop(node, f'/r{rate:g}', rate) for rate in RATES_HZ}
    processes, logs = {}, {}
    try:
        for rate, loop in loops.items():
            for name, argv in _commands(loop.namespace, rate).items():
                key = f'{name}{rate:g}'
                logs[key] = open(tmp_path / f'{key}.log', 'w+')
                processes[key] = subprocess.Popen(argv, stdout=logs[key],
                                                  stderr=subprocess.STDOUT,
                                                  stdin=subprocess.DEVNULL, env=dict(os.environ))
        # Every loop closed at reference 0 (commands answer angles) for a while, so that
        # each controller has measured its period.
        for loop in loops.values():
            loop.reference.publish(Float64(data=0.0))
        running = spin_until(lambda: all(len(loop.commands) >= 20
                                         for loop in loops.values()), 60.0)
        assert running, {rate: len(loop.commands) for rate, loop in loops.items()}
        step_s = time.monotonic()
        for loop in loops.values():
            loop.reference.publish(Float64(data=STEP_RAD))
        spin_until(lambda: time.monotonic() > step_s + RECORD_S + 1.5, RECORD_S + 5.0)
        assert all(p.poll() is None for p in processes.values())
        results = {rate: loop.metrics(step_s) for rate, loop in loops.items()}
    finally:
        for process in processes.values():
            stop_process(process)
    output = {}
    for key, log in logs.items():
        log.seek(0)
        output[key] = log.read()
        log.close()
    stalls = {rate: max(_longest_hold_s([t for t, _ in loop.angles], step_s),
                        _longest_hold_s([t for t, _ in loop.commands], step_s))
              for rate, loop in loops.items()}
    for rate, m in results.items():
        print(f'{rate:g} Hz camera: settling {m.settling_time_s:.3f} s, overshoot '
              f'{m.overshoot_fraction * 100:.2f} %, sse {m.steady_state_error_rad:.4f} rad '
              f'({len(loops[rate].angles)} angles; stalled {stalls[rate]:.3f} s'
              f'{", not judged" if stalls[rate] >= STALL_NOT_JUDGED_S else ""})', file=sys.stderr)
    for rate, m in results.items():
        assert m.steady_state_error_rad < 0.03, (rate, m)
        if stalls[rate] < STALL_NOT_JUDGED_S:
            assert m.settling_time_s < SETTLE_BOUND_S and m.overshoot_fraction < 0.05, (rate, m)
    for rate, loop in loops.items():
        # The controller says which period it uses, and that it is inside its valid range:
        # the period its angles came at in this run (the camera's, unless a loaded machine
        # delivered fewer: seen at 80 Hz, 21.9 ms against 12.5 ms).
        status = loop.status
        arrived_s = statistics.median(np.diff([t for t, _ in loop.angles if t >= step_s]))
        assert math.isclose(float(status['sample_period_in_force_s']), arrived_s,
                            rel_tol=0.2), (rate, arrived_s, status)
        assert status['sample_period_valid'] == 'true', (rate, status)
        # Arrival times are not capture times: a loaded machine that stalls the estimator
        # delivers its queued angles back to back, which the controller may read as an
        # excursion of the period; every excursion it reports must end inside the range.
        log = output[f'controller{rate:g}']
        assert log.count(' is outside [') == log.count(' is back inside ['), log
    for key, process in processes.items():
        assert process.returncode == 0 and 'Traceback' not in output[key], output[key]
    if all(stall >= STALL_NOT_JUDGED_S for stall in stalls.values()):
        pytest.xfail(f'every loop stalled during its step: {stalls}')


def test_longest_hold_is_the_longest_interval_of_the_step_less_the_usual_one():
    times = [0.1 * k for k in range(40)] + [4.35, 4.45]      # held 0.45 s after 3.9
    assert _longest_hold_s(times, 3.0) == pytest.approx(0.35)
    assert _longest_hold_s(times, 4.5 - RECORD_S - 1.0) == pytest.approx(0.0, abs=1e-9)
    assert _longest_hold_s([0.0, 0.1], 0.0) == math.inf       # too few to tell
