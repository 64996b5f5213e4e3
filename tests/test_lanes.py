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

"""Check that the fast lane is enforced by conftest.py's guard.

In a test without the `process` marker, starting a workspace executable or a Python child,
or initialising rclpy, fails loudly; other tools still run, and `node` tests count as
`process` tests.
"""

import subprocess
import sys

import pytest

import conftest
import testkit


@pytest.fixture
def guarded(request):
    """Return the guard as an unmarked test sees it (this test's own marker notwithstanding)."""
    saved = conftest._GUARD['item']
    conftest._GUARD['item'] = request.node
    try:
        yield
    finally:
        conftest._GUARD['item'] = saved


@pytest.mark.parametrize('argv', [
    [sys.executable, '-c', 'pass'],
    [str(testkit.WORKSPACE / 'scripts' / 'ros2_run'), 'plant_sim', 'plant'],
    ['bash', str(testkit.WORKSPACE / 'scripts' / 'run_experiment.sh'), '--help'],
    ['python3', '-c', 'pass'],
])
def test_an_unmarked_test_cannot_start_a_project_process(guarded, argv):
    with pytest.raises(conftest.MissingProcessMarker, match='pytest.mark.process'):
        subprocess.run(argv, capture_output=True, timeout=30)


def test_an_unmarked_test_cannot_run_one_through_the_shell_either(guarded):
    import os
    with pytest.raises(conftest.MissingProcessMarker, match='pytest.mark.process'):
        os.system(f'{sys.executable} -c pass')


def test_an_unmarked_test_cannot_initialise_rclpy(guarded):
    rclpy = pytest.importorskip('rclpy')
    with pytest.raises(conftest.MissingProcessMarker, match='initialises rclpy'):
        rclpy.init(context=rclpy.Context())


def test_an_unmarked_test_may_run_other_tools(guarded):
    assert subprocess.run(['true'], timeout=30).returncode == 0


class _Item:
    """What conftest's collection hook reads of a pytest item."""

    def __init__(self, path, *names):
        self.path, self.marks = path, set(names)

    def get_closest_marker(self, name):
        return name if name in self.marks else None

    def add_marker(self, mark):
        self.marks.add(mark.name)


def test_node_tests_are_process_tests():
    node, pure = _Item('a.py', 'node'), _Item('b.py')
    conftest.pytest_collection_modifyitems(None, [node, pure])
    assert node.marks == {'node', 'process'} and pure.marks == set()


def test_modules_with_process_tests_go_first_each_in_its_own_order():
    items = [_Item('pure.py'), _Item('mixed.py'), _Item('mixed.py', 'process'),
             _Item('pure.py'), _Item('nodes.py', 'node'), _Item('mixed.py')]
    order = list(items)
    conftest.pytest_collection_modifyitems(None, items)
    assert [order.index(item) for item in items] == [1, 2, 4, 5, 0, 3]


def test_the_guard_is_on_in_an_unmarked_test():
    """This test is unmarked, so the guard is on here; outside a test it is off."""
    assert conftest._GUARD['item'] is not None


def test_wait_for_returns_the_last_value_and_bounds_the_wait():
    values = iter([0, 0, 5])
    assert testkit.wait_for(lambda: next(values), 10.0) == 5
    assert testkit.wait_for(lambda: [], 0.05) == []


@pytest.mark.process
def test_stop_process_escalates_to_sigkill_for_a_child_that_ignores_sigterm(tmp_path):
    code = ('import signal, sys, time; signal.signal(signal.SIGTERM, signal.SIG_IGN); '
            'print("ready", flush=True); time.sleep(60)')
    proc = testkit.start([sys.executable, '-c', code], tmp_path / 'stubborn.log')
    assert testkit.wait_for(lambda: 'ready' in testkit.log_tail(proc.log_path), 30.0)
    assert testkit.stop_process(proc, timeout_s=0.5) == -9
    assert testkit.reap() == []


def test_stopped_cleanly_accepts_exit_0_and_only_the_deadline_during_teardown():
    dump = ('Timeout (0:00:02)!\nThread 0x7f (most recent call first):\n'
            '  File "/x/stop_signals.py", line 190 in end_process\n')
    assert testkit.stopped_cleanly(0, '')
    assert testkit.stopped_cleanly(1, 'stopping: command set to the safe pressure\n' + dump)
    assert not testkit.stopped_cleanly(1, 'ctl: stopped by an error: ValueError\n')
    stuck = 'Timeout (0:00:02)!\n  File "/x/node_main.py", line 79 in _spin\n'
    assert not testkit.stopped_cleanly(1, stuck)                        # never got to stop
    assert not testkit.stopped_cleanly(1, dump + 'Timeout (0:00:02)!\n' + stuck)   # the last
    assert not testkit.stopped_cleanly(2, dump) and not testkit.stopped_cleanly(None, dump)


def test_longest_gap_is_the_longest_interval():
    assert testkit.longest_gap_s([0.0, 0.1, 0.5, 0.6]) == pytest.approx(0.4)
    assert testkit.longest_gap_s([1.0]) == 0.0 and testkit.longest_gap_s([]) == 0.0


def test_send_until_sends_at_once_then_every_period_until_done():
    sent = []
    done = lambda: len(sent) >= 3   # noqa: E731
    times = testkit.send_until(lambda: sent.append(1), done, testkit.wait_for, 5.0, every_s=0.02)
    assert len(times) == 3 and all(b - a >= 0.02 for a, b in zip(times, times[1:]))
    assert testkit.send_until(lambda: sent.append(1), lambda: True, testkit.wait_for, 5.0) == []
    three_polls = lambda condition, _timeout_s: [condition() for _ in range(3)]  # noqa: E731
    assert len(testkit.send_until(lambda: None, lambda: False, three_polls, 5.0)) == 1
