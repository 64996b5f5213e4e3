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

"""`ros2 run actuator_bringup estimator_controller`: both nodes in one process.

In-process (a private rclpy context): the parameter files of both nodes are taken as they
are, a name neither node declares is refused, each frame gives one angle on actuator/angle
and one command (the controller gets the angle by the direct hand-off only, not a second
time over DDS), and a failing hand-off does not cost the angle. As processes in a namespace:
the composed process closes the loop with the plant, other nodes see both nodes and their
topics (rclpy's default QoS), SIGINT ends it with 0 Pa on the wire, and after a SIGKILL the
plant's command timeout empties the chamber.
"""

import signal
import subprocess
import sys
import time

import pytest
import rclpy
import testkit
import yaml
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Image
from std_msgs.msg import Float64

from actuator_bringup.estimator_controller import SPECS, make_nodes
from actuator_bringup.executables import resolve_executable
from actuator_bringup.scenario import package_config
from actuator_model import TABLE1
from actuator_ros_utils import topics
from actuator_ros_utils.qos import IMAGE_PUB_QOS, REFERENCE_PUB_QOS
from angle_estimator.estimator_node import SPECS as ESTIMATOR_SPECS
from angle_estimator.estimator_node import EstimatorNode
from operator_controller.controller_node import SPECS as CONTROLLER_SPECS
from plant_sim.camera import CameraParameters, CameraRenderer

ESTIMATOR_YAML = package_config('angle_estimator', 'estimator.yaml')
OPERATOR_YAML = package_config('operator_controller', 'operator.yaml')
DEEP = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=200,
                  reliability=ReliabilityPolicy.RELIABLE)
REFERENCE_RAD = 2.0


def test_the_two_nodes_declare_no_parameter_name_in_common():
    """A `/**` file reaches both nodes of the process.

    A name both declared would get one value meant for the other node.
    """
    estimator = {spec.name for spec in ESTIMATOR_SPECS}
    controller = {spec.name for spec in CONTROLLER_SPECS}
    assert estimator and controller and not estimator & controller
    assert len(SPECS) == len(estimator) + len(controller)


def _context(*ros_args):
    context = rclpy.Context()
    rclpy.init(context=context, args=['test', '--ros-args', *map(str, ros_args)])
    return context


def _frame(renderer, angle_rad, stamp_ns):
    image = renderer.render(angle_rad).image
    msg = Image(height=image.shape[0], width=image.shape[1], encoding='rgb8',
                step=image.shape[1] * 3, data=image.tobytes())
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 10**9)
    return msg


@pytest.fixture
def composed(wait):
    """Build make_nodes in a private context with both shipped files, a helper and an executor.

    The helper node publishes frames and records angles and commands; the executor spins
    all three.
    """
    from rclpy.executors import SingleThreadedExecutor
    context = _context('--params-file', ESTIMATOR_YAML, '--params-file', OPERATOR_YAML,
                       '-p', f'reference:={REFERENCE_RAD}')
    nodes = make_nodes(context=context)
    helper = rclpy.create_node('helper', context=context)
    executor = SingleThreadedExecutor(context=context)
    for node in (*nodes, helper):
        executor.add_node(node)
    got = {'angles': [], 'commands': []}
    helper.create_subscription(Float64, topics.ANGLE, lambda m: got['angles'].append(m.data),
                               DEEP)
    helper.create_subscription(Float64, topics.PRESSURE_CMD,
                               lambda m: got['commands'].append(m.data), DEEP)
    frames = helper.create_publisher(Image, topics.IMAGE, IMAGE_PUB_QOS)

    def spin_until(condition, timeout_s=20.0):
        return testkit.spin_until(executor, condition, timeout_s)
    try:
        yield nodes, helper, frames, got, spin_until
    finally:
        executor.shutdown()
        for node in (helper, *nodes):
            node.destroy_node()
        rclpy.try_shutdown(context=context)


@pytest.mark.process
def test_each_frame_gives_one_angle_and_one_command(composed):
    controller, estimator = nodes = composed[0]
    _, helper, frames, got, spin_until = composed
    assert [n.get_name() for n in nodes] == ['controller', 'estimator']
    # Each `/**` file took effect on the node that declares its names, -p as well.
    for node, path in ((estimator, ESTIMATOR_YAML), (controller, OPERATOR_YAML)):
        values = yaml.safe_load(path.read_text())['/**']['ros__parameters']
        values.pop('reference', None)   # the -p below wins
        assert values and all(node.get_parameter(k).value == pytest.approx(v)
                              if isinstance(v, float) else node.get_parameter(k).value == v
                              for k, v in values.items()), path
    assert controller.get_parameter('reference').value == REFERENCE_RAD
    assert topics.ANGLE not in {s.topic_name.lstrip('/') for s in controller.subscriptions}
    assert spin_until(lambda: frames.get_subscription_count() > 0
                      and helper.count_publishers(topics.PRESSURE_CMD) > 0)
    renderer = CameraRenderer(CameraParameters(), TABLE1.length_m)
    sent = 0
    for k, angle in enumerate((0.0, 0.05, 0.1, 0.15, 0.2, 0.25)):
        frames.publish(_frame(renderer, angle, (k + 1) * 100_000_000))
        sent += 1
        # One frame at a time: the estimator's subscription keeps only the newest frame.
        assert spin_until(lambda: len(got['angles']) == sent), (sent, got)
        assert spin_until(lambda: len(got['commands']) == sent), (sent, got)
        assert got['angles'][-1] == pytest.approx(angle, abs=0.02)
    spin_until(lambda: False, 0.3)   # a second copy of any angle would give a second command
    assert len(got['commands']) == len(got['angles']) == sent


def _names(helper):
    return {'controller', 'estimator'} & set(helper.get_node_names())


@pytest.mark.process
def test_a_name_no_node_declares_is_refused_and_the_nodes_are_released(wait):
    """The refusal names the key; the controller built before it is destroyed.

    A node left behind would still be in its context's graph, as built nodes are.
    """
    context = _context('--params-file', ESTIMATOR_YAML, '--params-file', OPERATOR_YAML,
                       '-p', 'kp_gain:=1.0')
    try:
        helper = rclpy.create_node('helper', context=context)
        with pytest.raises(ValueError, match=r"unknown parameter for node /\w+: 'kp_gain'"):
            make_nodes(context=context)
        assert wait(lambda: not _names(helper), 15.0), _names(helper)
        helper.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
    # The same query sees nodes that were built and kept: the check above can fail.
    context = _context('--params-file', ESTIMATOR_YAML, '--params-file', OPERATOR_YAML)
    try:
        helper = rclpy.create_node('helper', context=context)
        nodes = make_nodes(context=context)
        assert wait(lambda: _names(helper) == {'controller', 'estimator'}, 15.0)
        for node in (*nodes, helper):
            node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)


@pytest.mark.process
def test_a_failing_hand_off_still_publishes_the_angle(wait):
    from rclpy.executors import SingleThreadedExecutor

    def listener(_angle_rad):
        raise RuntimeError('controller broke')
    context = _context('--params-file', ESTIMATOR_YAML)
    estimator = EstimatorNode(angle_listener=listener, context=context)
    helper = rclpy.create_node('helper', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(estimator)
    executor.add_node(helper)
    angles = []
    helper.create_subscription(Float64, topics.ANGLE, lambda m: angles.append(m.data), DEEP)
    frames = helper.create_publisher(Image, topics.IMAGE, IMAGE_PUB_QOS)
    try:
        def spin_until(condition, timeout_s=20.0):
            return testkit.spin_until(executor, condition, timeout_s)
        assert spin_until(lambda: frames.get_subscription_count() > 0)
        frames.publish(_frame(CameraRenderer(CameraParameters(), TABLE1.length_m), 0.5, 10**8))
        assert spin_until(lambda: angles)
        assert angles == [pytest.approx(0.5, abs=0.02)]
        assert estimator.measured_frames == 1 and estimator.rejected_frames == 0
    finally:
        executor.shutdown()
        helper.destroy_node()
        estimator.destroy_node()
        rclpy.try_shutdown(context=context)


# ---- as processes ----------------------------------------------------------------------------
def _argv(*extra):
    return [resolve_executable('actuator_bringup', 'estimator_controller'), '--ros-args',
            '--params-file', str(ESTIMATOR_YAML), '--params-file', str(OPERATOR_YAML), *extra]


@pytest.mark.process
def test_an_unknown_name_refuses_start_up_in_one_line():
    proc = subprocess.run(_argv('-p', 'metod:=hsv'), capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 2, proc.stderr
    lines = [line for line in proc.stderr.splitlines() if 'estimator_controller' in line]
    assert len(lines) == 1 and "'metod' (did you mean method" in lines[0], proc.stderr
    assert 'Traceback' not in proc.stderr


#: slack on the upper time bound of a SIGKILL: scheduling on a loaded machine (as test_faults)
LOAD_SLACK_S = 3.0
NAMESPACE = '/arm7'


@pytest.mark.process
def test_the_composed_process_in_a_namespace_closes_the_loop_and_fails_safe(ros_context,
                                                                            tmp_path):
    """The plant + estimator_controller in a namespace: the true angle reaches the reference.

    Outsiders see /arm7/estimator and /arm7/controller, the angle with rclpy's default QoS
    and one command per angle. SIGINT: 0 Pa last and exit code 0. Started again and
    killed with SIGKILL: the plant's command timeout empties the chamber.
    """
    from testkit import stop_process
    from plant_sim.parameters import DEFAULTS as PLANT
    context, executor, spin_until = ros_context
    probe = rclpy.create_node('composed_probe', context=context)
    executor.add_node(probe)
    got = {'truth': [], 'angles': [], 'commands': [], 'chamber': []}
    for key, topic in (('truth', topics.ANGLE_TRUE), ('angles', topics.ANGLE),
                       ('commands', topics.PRESSURE_CMD), ('chamber', topics.PRESSURE_TRUE)):
        probe.create_subscription(Float64, f'{NAMESPACE}/{topic}', lambda m, k=key: got[k].append(
            (time.monotonic(), m.data)), 10)   # rclpy's default QoS: reliable, depth 10
    reference = probe.create_publisher(Float64, f'{NAMESPACE}/{topics.ANGLE_REF}',
                                       REFERENCE_PUB_QOS)
    reference.publish(Float64(data=REFERENCE_RAD))
    ns = ['-r', f'__ns:={NAMESPACE}']
    argv = {'plant': [resolve_executable('plant_sim', 'plant'), '--ros-args', *ns],
            'composed': _argv(*ns)}
    procs = {}

    def start(name):
        with open(tmp_path / f'{name}.log', 'a') as log:
            procs[name] = subprocess.Popen(argv[name], stdout=log, stderr=subprocess.STDOUT)
        return procs[name]

    def output():
        return '\n'.join(f'--- {n}:\n{(tmp_path / f"{n}.log").read_text()[-2000:]}'
                         for n in procs)

    def tracking(since_s):
        recent = [v for t, v in got['truth'][-10:] if t > since_s]
        return len(recent) == 10 and all(abs(v - REFERENCE_RAD) < 0.05 for v in recent)
    try:
        start('plant')
        composed = start('composed')
        started_s = time.monotonic()
        assert spin_until(lambda: tracking(started_s), 90.0), (got['truth'][-3:], output())
        nodes = set(probe.get_fully_qualified_node_names())
        assert {f'{NAMESPACE}/{n}' for n in ('plant', 'estimator', 'controller')} <= nodes, nodes
        subscribers = {i.node_name for i in probe.get_subscriptions_info_by_topic(
            f'{NAMESPACE}/{topics.ANGLE}')}
        assert 'controller' not in subscribers     # it gets the angle in the process
        assert 'controller' in {i.node_name for i in probe.get_subscriptions_info_by_topic(
            f'{NAMESPACE}/{topics.ANGLE_REF}')}
        # A window of 3 s: one command per angle (the controller never sees an angle twice).
        window_s = time.monotonic()
        spin_until(lambda: False, 3.0)
        angles = [t for t, _ in got['angles'] if t > window_s]
        commands = [t for t, _ in got['commands'] if t > window_s]
        assert len(angles) >= 15, output()
        assert abs(len(commands) - len(angles)) <= 2, (len(commands), len(angles))
        composed.send_signal(signal.SIGINT)
        assert composed.wait(timeout=20) == 0, output()
        assert spin_until(lambda: got['commands'] and got['commands'][-1][1] == 0.0, 10.0), \
            got['commands'][-3:]
        # Again, then SIGKILL: no 0 Pa from anyone but the plant's own timeout.
        composed = start('composed')
        started_s = time.monotonic()
        assert spin_until(lambda: tracking(started_s), 90.0), (got['truth'][-3:], output())
        held_pa = got['chamber'][-1][1]
        assert held_pa > 1000.0, held_pa
        composed.kill()
        killed_s = time.monotonic()
        composed.wait(timeout=10)
        assert spin_until(lambda: got['chamber'][-1][1] < 0.01 * held_pa, 10.0 + LOAD_SLACK_S)
        empty_s = next(t for t, v in got['chamber'] if t > killed_s and v < 0.01 * held_pa) \
            - killed_s
        last_command_s = max(t for t, _ in got['commands'])
        emptying_s = (PLANT['tube_delay_s'] + 5 * PLANT['regulator_time_constant_s']
                      + 1.0 / PLANT['camera_rate_hz'])
        due_s = last_command_s - killed_s + PLANT['command_timeout_s']
        print(f'estimator_controller SIGKILL: chamber below 1 % {empty_s:.3f} s after the '
              f'kill ({last_command_s - killed_s:+.3f} s: the last command)', file=sys.stderr)
        assert due_s - 0.2 <= empty_s <= due_s + emptying_s + LOAD_SLACK_S, (empty_s, due_s)
    finally:
        for proc in procs.values():
            stop_process(proc)
    assert 'Traceback' not in output(), output()
