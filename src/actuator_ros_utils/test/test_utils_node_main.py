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

"""Check run_node as a process: one-line start-up errors, on_shutdown() on every way out.

on_shutdown() runs on SIGINT/SIGTERM and after an error while the node can still publish
(the controller's 0 Pa on stop relies on this), with either executor.
"""

import os
import pathlib
import signal
import subprocess
import sys

import pytest

NODE = pathlib.Path(__file__).with_name('safe_stop_node.py')

pytestmark = pytest.mark.process


def start(*ros_args, executor=None, **kwargs):
    env = dict(os.environ)
    if executor is not None:
        env['ACTUATOR_ROS_EXECUTOR'] = executor
    return subprocess.Popen([sys.executable, str(NODE), '--ros-args', *ros_args], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kwargs)


STARTUP_ERRORS = [
    (['--params-file', '{tmp}/broken.yaml'], 'is not valid YAML at line 2'),
    (['--params-file', '{tmp}/list.yaml'], 'must be a mapping of node names'),
    (['--params-file', '{tmp}/missing.yaml'], 'does not exist'),
    (['-p', 'level:='], "couldn't parse parameter override rule"),
    (['--nonsense'], 'unknown ROS argument(s): --nonsense'),
    (['-p', 'levl:=1.0'], "unknown parameter for node /safe_stop: 'levl' (did you mean level?)"),
    (['-p', 'level:=11.0'], 'level'),
    (['-p', 'fail_on_start:=true'], 'asked to fail'),
]


@pytest.fixture(scope='module')
def startup_errors(tmp_path_factory):
    """Start every start-up error case at once: index -> the Popen, its output read by the test.

    Each is an interpreter importing rclpy: side by side they overlap.
    """
    tmp = tmp_path_factory.mktemp('startup')
    (tmp / 'broken.yaml').write_text('a: [1\n')
    (tmp / 'list.yaml').write_text('- 1\n')
    procs = [start(*[a.format(tmp=tmp) for a in args]) for args, _ in STARTUP_ERRORS]
    try:
        yield procs
    finally:
        for proc in procs:
            if proc.poll() is None:
                proc.kill()
            proc.communicate(timeout=10)


@pytest.mark.parametrize('case', range(len(STARTUP_ERRORS)),
                         ids=[words for _, words in STARTUP_ERRORS])
def test_start_up_errors_are_one_line_and_exit_code_2(startup_errors, case):
    words = STARTUP_ERRORS[case][1]
    proc = startup_errors[case]
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 2, err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith('safe_stop: ') and words in lines[0], err
    assert 'Traceback' not in err


def test_an_unknown_executor_is_refused_in_one_line():
    proc = start(executor='threads')
    _out, err = proc.communicate(timeout=60)
    assert proc.returncode == 2, err
    assert err.strip() == ("safe_stop: ACTUATOR_ROS_EXECUTOR='threads' is not one of: events, "
                           'single'), err


SHUTDOWN_CASES = [(sig, executor) for executor in ('events', 'single')
                  for sig in (signal.SIGINT, signal.SIGTERM)]
ERROR_CASES = ['events', 'single']


@pytest.fixture(scope='module')
def nodes():
    """Start every running node these tests stop at once, with the test's peer recording each.

    Each is in a namespace of its own, so their start-up and discovery overlap instead of
    adding up; the peer records each one's `value`: key -> SimpleNamespace(proc, got,
    fail).
    """
    from types import SimpleNamespace

    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from std_msgs.msg import Float64

    import testkit
    context = rclpy.Context()
    rclpy.init(context=context)
    executor = SingleThreadedExecutor(context=context)
    peer = rclpy.create_node('safe_stop_peer', context=context)
    executor.add_node(peer)
    keys = [(sig.name, ex) for sig, ex in SHUTDOWN_CASES] + [('error', ex) for ex in ERROR_CASES]
    running = {}
    try:
        for key in keys:
            namespace = '/' + '_'.join(key).lower()
            got = []
            peer.create_subscription(Float64, f'{namespace}/value',
                                     lambda m, got=got: got.append(m.data), 10)
            fail = peer.create_publisher(Float64, f'{namespace}/fail', 10)
            running[key] = SimpleNamespace(
                proc=start('-r', f'__ns:={namespace}', executor=key[1]), got=got, fail=fail)
        yield SimpleNamespace(running=running,
                              spin_until=lambda c, t: testkit.spin_until(executor, c, t))
    finally:
        for node in running.values():
            if node.proc.poll() is None:
                node.proc.kill()
            node.proc.communicate(timeout=10)
        executor.shutdown()
        peer.destroy_node()
        rclpy.try_shutdown(context=context)


@pytest.mark.parametrize('sig, executor', SHUTDOWN_CASES,
                         ids=[f'{sig.name}-{ex}' for sig, ex in SHUTDOWN_CASES])
def test_on_shutdown_publishes_before_the_node_goes(nodes, sig, executor):
    node = nodes.running[(sig.name, executor)]
    got, spin_until = node.got, nodes.spin_until
    try:
        assert spin_until(lambda: len(got) >= 3, 60.0), 'the node never published'
        node.proc.send_signal(sig)
        assert spin_until(lambda: got[-1] == 0.0, 30.0), got[-5:]
        assert node.proc.wait(timeout=30) == 0
    finally:
        if node.proc.poll() is None:
            node.proc.kill()
        node.proc.communicate(timeout=10)
    assert set(got[:-1]) == {5.0}


@pytest.mark.parametrize('executor', ERROR_CASES)
def test_an_error_in_a_callback_stops_the_node_safely(nodes, executor):
    """Exit code 1 with the error in one line, and on_shutdown's 0.0 as the last value."""
    from std_msgs.msg import Float64
    node = nodes.running[('error', executor)]
    got, spin_until = node.got, nodes.spin_until
    try:
        assert spin_until(lambda: len(got) >= 3, 60.0), 'the node never published'

        def stopped():
            node.fail.publish(Float64(data=1.0))  # until it matched and arrived
            return got[-1] == 0.0
        assert spin_until(stopped, 30.0), got[-5:]
        assert node.proc.wait(timeout=30) == 1
    finally:
        if node.proc.poll() is None:
            node.proc.kill()
        _out, err = node.proc.communicate(timeout=10)
    assert set(got[:-1]) == {5.0}
    assert 'safe_stop: stopped by an error: RuntimeError: asked to fail while running' in err
