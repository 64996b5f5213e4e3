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

"""A grasp over DDS: plant (with an object), angle estimator and grasp node as processes.

The real executables, as a user starts them: `plant_sim plant` with a rigid
disc the tip meets head-on at 2 rad and a 10 Hz camera, `angle_estimator
estimator` on its images, `operator_controller grasp` on the estimated angle
and the plant's chamber pressure. The test publishes the angle reference,
the force set points and the grasp switch, and records the true contact
force (plant/grip_force_true), the estimate and the contact flag.

Bounds: contact within 0.3 s of touch (touch = the first true-force sample
> 0; both sampled at 10 Hz, so the figure has a 0.1 s resolution), each
force step within +-5 % after 1.0 s, the estimate within 10 % of the true
force, no command above the force limit's pressure (the true force stays
under the limit), released to 0 N. Figures printed (docs/grip.md).
"""

import math
import os
import subprocess
import sys
import time

import numpy as np
import pytest
from std_msgs.msg import Bool, Float64

from actuator_model import TABLE1
from actuator_model.grip import head_on_disc
from actuator_ros_utils.executables import resolve_executable
from testkit import stop_process
from actuator_ros_utils.qos import REFERENCE_PUB_QOS, STATE_PUB_QOS, STATE_SUB_QOS

pytestmark = pytest.mark.process

FORCE_STEPS_N = (0.3e-3, 0.5e-3)
HOLD_S = 3.0
FORCE_LIMIT_N = 0.8e-3


def _commands(namespace):
    obj = head_on_disc(2.0, 1e-3, TABLE1.length_m)
    ns = ['-r', f'__ns:={namespace}']
    return {
        'plant': [resolve_executable('plant_sim', 'plant'), '--ros-args', *ns,
                  '-p', 'object_enabled:=true', '-p', f'object_along_m:={obj.centre_along_m}',
                  '-p', f'object_lateral_m:={obj.centre_lateral_m}',
                  '-p', f'object_radius_m:={obj.radius_m}'],
        'estimator': [resolve_executable('angle_estimator', 'estimator'), '--ros-args', *ns],
        'grasp': [resolve_executable('operator_controller', 'grasp'), '--ros-args', *ns,
                  '-p', f'force_limit_n:={FORCE_LIMIT_N}'],
    }


class _Record:
    def __init__(self, node, namespace):
        self.true, self.estimate, self.contact, self.commands = [], [], [], []
        for topic, kind, store in (('plant/grip_force_true', Float64, self.true),
                                   ('actuator/grip_force', Float64, self.estimate),
                                   ('actuator/contact', Bool, self.contact),
                                   ('actuator/pressure_cmd', Float64, self.commands)):
            node.create_subscription(kind, f'{namespace}/{topic}', lambda m, s=store: s.append(
                (time.monotonic(), float(m.data))), STATE_SUB_QOS)

    @staticmethod
    def between(samples, start, end):
        return [(t, v) for t, v in samples if start <= t < end]


def test_grasp_over_dds(ros_context, tmp_path):
    import rclpy
    context, executor, spin_until = ros_context
    node = rclpy.create_node('grasp_dds_probe', context=context)
    executor.add_node(node)
    namespace = '/grip'
    record = _Record(node, namespace)
    reference = node.create_publisher(Float64, f'{namespace}/actuator/angle_ref',
                                      REFERENCE_PUB_QOS)
    force_ref = node.create_publisher(Float64, f'{namespace}/actuator/grip_force_ref',
                                      STATE_PUB_QOS)
    grasp = node.create_publisher(Bool, f'{namespace}/actuator/grasp', STATE_PUB_QOS)
    processes, logs = {}, {}
    try:
        for name, argv in _commands(namespace).items():
            logs[name] = open(tmp_path / f'{name}.log', 'w+')
            processes[name] = subprocess.Popen(argv, stdout=logs[name], stderr=subprocess.STDOUT,
                                               stdin=subprocess.DEVNULL, env=dict(os.environ))
        reference.publish(Float64(data=0.0))
        assert spin_until(lambda: len(record.commands) >= 10 and force_ref
                          .get_subscription_count() and grasp.get_subscription_count(), 60.0), \
            len(record.commands)
        force_ref.publish(Float64(data=FORCE_STEPS_N[0]))
        reference.publish(Float64(data=3.0))
        grasp.publish(Bool(data=True))
        start = time.monotonic()
        assert spin_until(lambda: any(v > 0.5 for _, v in record.contact), 15.0), 'no contact'
        contact_s = next(t for t, v in record.contact if v > 0.5)
        touch_s = next(t for t, v in record.true if v > 0.0)
        step_times = [contact_s]
        spin_until(lambda: time.monotonic() > contact_s + HOLD_S, HOLD_S + 2.0)
        for force in FORCE_STEPS_N[1:]:
            step_times.append(time.monotonic())
            force_ref.publish(Float64(data=force))
            spin_until(lambda: time.monotonic() > step_times[-1] + HOLD_S, HOLD_S + 2.0)
        release_s = time.monotonic()
        reference.publish(Float64(data=0.0))
        grasp.publish(Bool(data=False))
        spin_until(lambda: time.monotonic() > release_s + 2.0, 4.0)
        assert all(p.poll() is None for p in processes.values())
    finally:
        for process in processes.values():
            stop_process(process)
    for name, log in logs.items():
        log.seek(0)
        text = log.read()
        log.close()
        if name == 'grasp':
            print(text[-3000:], file=sys.stderr)
    delay = contact_s - touch_s
    print(f'over DDS: approach {contact_s - start:.2f} s, contact {delay:.2f} s after touch',
          file=sys.stderr)
    ends = (*step_times[1:], release_s)
    for force, begin, end in zip(FORCE_STEPS_N, step_times, ends):
        true = np.array(_Record.between(record.true, begin, end))
        estimate = np.array(_Record.between(record.estimate, end - 0.5, end))
        settled = true[true[:, 0] >= begin + 1.0, 1]
        outside = np.abs(true[:, 1] - force) > 0.05 * force
        settle = 0.0 if not outside.any() else true[np.flatnonzero(outside)[-1], 0] - begin
        print(f'  {force * 1e3:.2f} mN: settled (+-5 %) after {settle:.2f} s, true '
              f'{settled.min() * 1e3:.4f} .. {settled.max() * 1e3:.4f} mN, estimate '
              f'{estimate[:, 1].mean() * 1e3:.4f} mN', file=sys.stderr)
        assert np.all(np.abs(settled - force) <= 0.05 * force), (force, settled)
        assert abs(estimate[:, 1].mean() - settled[-5:].mean()) <= 0.10 * force
    assert 0.0 <= delay <= 0.3 + 0.1, delay   # + one 10 Hz sample of the true force
    assert max(v for _, v in record.true) <= FORCE_LIMIT_N
    released = _Record.between(record.true, release_s + 1.5, math.inf)
    assert released and all(v == 0.0 for _, v in released)


def test_grasp_node_killed_mid_grip_vents_the_chamber(ros_context, tmp_path):
    """SIGKILL of the grasp node while it holds 0.5 mN: the plant's command timeout (0.5 s)
    brings the setpoint to 0 Pa; the chamber and the force follow.
    """
    import rclpy
    context, executor, spin_until = ros_context
    node = rclpy.create_node('grasp_kill_probe', context=context)
    executor.add_node(node)
    namespace = '/grip_kill'
    record = _Record(node, namespace)
    pressures = []
    node.create_subscription(Float64, f'{namespace}/plant/pressure', lambda m: pressures.append(
        (time.monotonic(), m.data)), STATE_SUB_QOS)
    reference = node.create_publisher(Float64, f'{namespace}/actuator/angle_ref',
                                      REFERENCE_PUB_QOS)
    force_ref = node.create_publisher(Float64, f'{namespace}/actuator/grip_force_ref',
                                      STATE_PUB_QOS)
    grasp = node.create_publisher(Bool, f'{namespace}/actuator/grasp', STATE_PUB_QOS)
    processes = {}
    try:
        for name, argv in _commands(namespace).items():
            processes[name] = subprocess.Popen(argv, stdout=subprocess.DEVNULL,
                                               stderr=subprocess.DEVNULL,
                                               stdin=subprocess.DEVNULL, env=dict(os.environ))
        reference.publish(Float64(data=0.0))
        assert spin_until(lambda: len(record.commands) >= 10 and force_ref
                          .get_subscription_count() and grasp.get_subscription_count(), 60.0)
        force_ref.publish(Float64(data=0.5e-3))
        reference.publish(Float64(data=3.0))
        grasp.publish(Bool(data=True))
        assert spin_until(lambda: record.true and abs(record.true[-1][1] - 0.5e-3) < 0.05e-3,
                          20.0), record.true[-3:]
        held_pa = pressures[-1][1]
        processes['grasp'].kill()
        killed_s = time.monotonic()
        processes['grasp'].wait(timeout=10.0)
        assert spin_until(lambda: pressures[-1][1] < 0.01 * held_pa and record.true[-1][1] == 0.0,
                          5.0), pressures[-3:]
        vented_s = pressures[-1][0] - killed_s
        last_command_s = record.commands[-1][0] - killed_s
        trace = [(round(t - killed_s, 3), round(p)) for t, p in pressures if t > killed_s]
        # A starved plant (the loaded machine) publishes nothing for a while and checks its
        # timeout late: that stall is the machine's, not the contract's.
        after = [killed_s] + [t for t, _ in pressures if t > killed_s]
        stall_s = max(0.0, max(b - a for a, b in zip(after, after[1:])) - 0.1)
    finally:
        for process in processes.values():
            stop_process(process)
    print(f'grasp node killed holding {held_pa:.0f} Pa: chamber below 1 % and no force after '
          f'{vented_s:.2f} s (last command {last_command_s:.2f} s, plant stalled '
          f'{stall_s:.2f} s); chamber {trace}', file=sys.stderr)
    # the plant's timeout 0.5 s + its 0.1 s check + 1 % of the 50 ms regulator lag (0.25 s)
    # + one frame (0.1 s) = 0.95 s; measured 0.80-0.87 s (1.30 s with a 0.9 s plant stall)
    assert last_command_s < 0.2 and vented_s - stall_s <= 1.0
