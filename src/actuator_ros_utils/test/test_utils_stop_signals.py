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

"""Check stop_signals' pure parts: on_shutdown runs once and only while rclpy is up.

Install off the main thread changes nothing (the signals themselves:
test_utils_node_main.py).
"""

import os
import signal
import threading

import pytest

from actuator_ros_utils import stop_signals


class Node:
    def __init__(self, fail=False):
        self.calls = 0
        self.fail = fail

    def on_shutdown(self):
        self.calls += 1
        if self.fail:
            raise RuntimeError('cannot publish')


@pytest.fixture
def rclpy_ok(monkeypatch):
    state = {'ok': True}
    monkeypatch.setattr(stop_signals.rclpy, 'ok', lambda: state['ok'])
    return state


def test_on_shutdown_runs_once(rclpy_ok):
    node = Node()
    assert stop_signals.safe_stop(node, 'prog') is True
    assert stop_signals.safe_stop(node, 'prog') is False
    assert node.calls == 1


def test_no_on_shutdown_once_rclpy_is_down(rclpy_ok):
    rclpy_ok['ok'] = False
    node = Node()
    assert stop_signals.safe_stop(node, 'prog') is False
    assert node.calls == 0


def test_a_node_without_on_shutdown_is_skipped(rclpy_ok):
    assert stop_signals.safe_stop(object(), 'prog') is False


def test_a_failing_on_shutdown_is_reported_not_raised(rclpy_ok, capsys):
    node = Node(fail=True)
    assert stop_signals.safe_stop(node, 'prog') is True
    assert capsys.readouterr().err == 'prog: on_shutdown failed: RuntimeError: cannot publish\n'


def test_two_threads_asking_at_once_stop_the_node_once(rclpy_ok):
    node = Node()
    threads = [threading.Thread(target=stop_signals.safe_stop, args=(node, 'prog'))
               for _ in range(8)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(timeout=10)
    assert node.calls == 1


def test_install_off_the_main_thread_leaves_the_handlers_alone():
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    signals = stop_signals.StopSignals(threading.Event(), 'prog')
    worker = threading.Thread(target=signals.install)
    worker.start()
    worker.join(timeout=10)
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before
    signals.restore()
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before


def test_a_signal_sets_the_stop_and_wakes_the_executor(monkeypatch):
    monkeypatch.setattr(stop_signals.faulthandler, 'dump_traceback_later',
                        lambda *a, **k: None)   # no deadline in the test process
    stop = threading.Event()
    signals = stop_signals.StopSignals(stop, 'prog')
    woken = []
    signals.executor = type('Executor', (), {'wake': lambda self: woken.append(True)})()
    signals._stopping(signal.SIGTERM)
    assert stop.is_set() and woken == [True]
    assert signals.received == signal.SIGTERM


class ScriptedEvent:
    """Stand in for main_stopping: each wait returns the next scripted answer."""

    def __init__(self, answers):
        self.answers = list(answers)
        self.waits = []

    def wait(self, timeout_s):
        self.waits.append(timeout_s)
        return self.answers.pop(0)


@pytest.mark.parametrize('python_ran, answers, waits, stands_in', [
    (False, [False], [stop_signals.STOP_GRACE_S], True),          # blocked in C
    (False, [True], [stop_signals.STOP_GRACE_S], False),          # stopped in time
    (True, [False, True],                                         # slow, not blocked
     [stop_signals.STOP_GRACE_S, stop_signals.STOP_BUSY_GRACE_S - stop_signals.STOP_GRACE_S],
     False),
    (True, [False, False],                                        # runs Python, never stops
     [stop_signals.STOP_GRACE_S, stop_signals.STOP_BUSY_GRACE_S - stop_signals.STOP_GRACE_S],
     True),
], ids=['blocked', 'in-time', 'slow', 'stuck-in-python'])
def test_the_signal_thread_stands_in_only_for_a_main_thread_that_does_not_stop(
        monkeypatch, python_ran, answers, waits, stands_in):
    monkeypatch.setattr(stop_signals.faulthandler, 'dump_traceback_later',
                        lambda *a, **k: None)
    signals = stop_signals.StopSignals(threading.Event(), 'prog')
    signals.main_stopping = ScriptedEvent(answers)
    stood_in = []
    monkeypatch.setattr(signals, '_stop_for_the_main_thread', lambda: stood_in.append(True))
    if python_ran:
        signals.python_ran.set()
    signals._read_fd, write_fd = os.pipe()
    try:
        os.write(write_fd, bytes([signal.SIGINT]))
        signals._watch()
    finally:
        os.close(signals._read_fd)
        os.close(write_fd)
    assert signals.stop.is_set() and signals.received == signal.SIGINT
    assert signals.main_stopping.waits == waits
    assert stood_in == ([True] if stands_in else [])
    assert stop_signals.STOP_GRACE_S < stop_signals.STOP_BUSY_GRACE_S \
        < stop_signals.STOP_DEADLINE_S - stop_signals.STOP_ACK_S
    # The stand-in ends the process before the 1 s a stop is promised in (docs/safety.md).
    assert stop_signals.STOP_GRACE_S + stop_signals.STOP_STAND_IN_S < 1.0


def test_the_python_handler_marks_a_main_thread_that_runs_python(monkeypatch):
    monkeypatch.setattr(stop_signals.faulthandler, 'dump_traceback_later',
                        lambda *a, **k: None)
    signals = stop_signals.StopSignals(threading.Event(), 'prog')
    assert not signals.python_ran.is_set()
    signals._handler(signal.SIGTERM, None)
    assert signals.python_ran.is_set() and signals.stop.is_set()


class _FakeClock:
    def __init__(self):
        self.now_s = 0.0

    def __call__(self):
        return self.now_s

    def sleep(self, seconds):
        self.now_s += seconds


class _Publisher:
    """Acknowledged after acked_s of the fake clock, or never (None)."""

    def __init__(self, clock, acked_s):
        self.clock, self.acked_s, self.timeouts_s = clock, acked_s, []

    def wait_for_all_acked(self, timeout):
        timeout_s = timeout.nanoseconds * 1e-9
        self.timeouts_s.append(timeout_s)
        waited_s = timeout_s if self.acked_s is None else min(self.acked_s, timeout_s)
        self.clock.sleep(waited_s)
        return waited_s < timeout_s or self.acked_s is not None


def test_linger_waits_for_the_acknowledgements_within_its_bounds():
    from types import SimpleNamespace
    clock = _FakeClock()
    # Acknowledged at once: the best-effort readers' STOP_LINGER_S still passes.
    node = SimpleNamespace(publishers=[_Publisher(clock, 0.0)])
    assert stop_signals.linger([node], clock, clock.sleep) == pytest.approx(
        stop_signals.STOP_LINGER_S)
    # A reliable reader that takes 0.5 s (a loaded machine): waited for, past the minimum.
    clock.now_s = 0.0
    slow = SimpleNamespace(publishers=[_Publisher(clock, 0.5), _Publisher(clock, 0.1)])
    assert stop_signals.linger([slow], clock, clock.sleep) == pytest.approx(0.6)
    # One that never acknowledges: at most STOP_ACK_S in all, the others not waited for.
    clock.now_s = 0.0
    never, after = _Publisher(clock, None), _Publisher(clock, 0.0)
    stuck = SimpleNamespace(publishers=[never, after])
    assert stop_signals.linger([stuck], clock, clock.sleep) == pytest.approx(
        stop_signals.STOP_ACK_S)
    assert never.timeouts_s == [pytest.approx(stop_signals.STOP_ACK_S)] and after.timeouts_s == []
    # A node without publishers (or whose call fails) costs only the minimum.
    clock.now_s = 0.0
    assert stop_signals.linger([SimpleNamespace()], clock, clock.sleep) == pytest.approx(
        stop_signals.STOP_LINGER_S)


def test_the_stand_in_stops_then_lingers_in_what_is_left_of_its_budget():
    calls = []
    report = stop_signals.stand_in(
        ['a', 'b'], 'prog', budget_s=5.0, stop=lambda node: calls.append(node) or node == 'b',
        wait=lambda nodes, ack_s: calls.append(('linger', nodes, ack_s)))
    assert report == '' and stop_signals.stand_in_exit_code(report) == stop_signals.EXIT_OK
    assert calls[:2] == ['a', 'b'] and calls[2][:2] == ('linger', ['a', 'b'])
    assert 0.0 < calls[2][2] <= 5.0


def test_the_stand_in_gives_up_on_an_on_shutdown_blocked_in_the_middleware():
    release, lingered = threading.Event(), []
    try:
        report = stop_signals.stand_in(
            ['node'], 'prog', budget_s=0.05, stop=lambda node: release.wait(30.0),
            wait=lambda nodes, ack_s: lingered.append(ack_s))
    finally:
        release.set()
    assert 'prog: on_shutdown had not returned 0.05 s into the stop' in report
    assert "command timeout takes it to 0 Pa" in report
    assert stop_signals.stand_in_exit_code(report) == stop_signals.EXIT_FAILED


def test_the_stand_in_does_not_linger_when_no_node_had_an_on_shutdown():
    lingered = []
    assert stop_signals.stand_in(['node'], 'prog', budget_s=5.0, stop=lambda node: False,
                                 wait=lambda nodes, ack_s: lingered.append(ack_s)) == ''
    assert lingered == []


def test_release_within_bounds_a_release_that_blocks():
    done = []
    assert stop_signals.release_within(lambda: done.append(1), None) and done == [1]
    assert stop_signals.release_within(lambda: done.append(2), 5.0) and done == [1, 2]
    release = threading.Event()
    try:
        assert not stop_signals.release_within(lambda: release.wait(30.0), 0.05)
    finally:
        release.set()
    assert stop_signals.release_within(lambda: 1 / 0, 5.0)      # an error is no hang


def test_the_release_runs_until_1_s_after_the_signal_at_least_0_3_s_within_the_deadline():
    budget = stop_signals.release_budget_s
    assert budget(0.1) == pytest.approx(0.9)     # until STOP_EXIT_BY_S
    assert budget(0.8) == pytest.approx(0.3)     # a late safe stop: at least 0.3 s
    assert budget(1.6) == pytest.approx(0.2)     # never past the deadline less its margin
    assert budget(1.9) < 0.0                     # nothing left: exit at once


@pytest.mark.parametrize('blocks, code', [(False, 0), (True, 0), (True, 1)])
def test_end_process_exits_with_its_code_when_dds_is_slow_to_go(monkeypatch, capsys, blocks,
                                                                 code):
    exits = []

    def fake_exit(value):
        exits.append(value)
        raise SystemExit(value)

    monkeypatch.setattr(stop_signals.os, '_exit', fake_exit)
    release, hold, timers = [], threading.Event(), []
    now = [100.0]
    # The signal came 1.5 s ago: 2.0 - 0.2 - 1.5 = 0.3 s left for the release.
    with pytest.raises(SystemExit):
        try:
            stop_signals.end_process(code, received_s=98.5, clock=lambda: now[0],
                                     release=lambda: hold.wait(30.0) if blocks
                                     else release.append(True),
                                     exit_timer=lambda *args: timers.append(args) or True)
        finally:
            hold.set()
    assert exits == [code]
    # The C timer that ends a release holding the GIL: the same code, just after the budget.
    assert timers == [(code, pytest.approx(0.3 + stop_signals.EXIT_TIMER_MARGIN_S))]
    err = capsys.readouterr().err
    assert ('releasing DDS took longer than the 0.30 s left' in err) == blocks
    assert release == ([] if blocks else [True])


#: A child whose release holds the GIL in C for 5 s (ctypes.PyDLL keeps it, as rclpy's
#: destroy of a node does around the middleware's teardown): end_process must end it with
#: its code from the C timer, 0.9 s + the margin after the signal, before the sleep returns.
_GIL_HELD_RELEASE = """
import ctypes, sys, time
from actuator_ros_utils import stop_signals
def release():
    ctypes.PyDLL(None).sleep(5)
    print('the release returned', flush=True)
print('releasing', flush=True)
stop_signals.end_process(7, received_s=time.monotonic() - 0.1, release=release)
"""


@pytest.mark.process
def test_a_release_that_holds_the_gil_is_ended_with_the_processs_code():
    import subprocess
    import sys
    done = subprocess.run([sys.executable, '-c', _GIL_HELD_RELEASE], capture_output=True,
                          text=True, timeout=60)
    assert done.stdout.startswith('releasing'), (done.stdout, done.stderr)
    assert 'the release returned' not in done.stdout, done.stdout   # it was not waited for
    assert done.returncode == 7, (done.returncode, done.stderr)


def test_the_exit_timer_is_armed_where_the_c_library_has_posix_timers(monkeypatch):
    """arm_exit_timer's structures have the sizes of Linux's (a wrong layout could crash)."""
    import ctypes
    assert ctypes.sizeof(stop_signals._Sigevent) == 64
    assert ctypes.sizeof(stop_signals._Itimerspec) == 32
    monkeypatch.setattr(stop_signals.ctypes, 'CDLL', lambda *a, **k: object())
    assert stop_signals.arm_exit_timer(0, 1.0) is False   # no timer_create: not armed
