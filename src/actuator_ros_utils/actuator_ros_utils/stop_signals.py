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

"""SIGINT/SIGTERM stop a node process safely, whatever its main thread is doing.

The contract, for every node started by `node_main.run_node`:

- a signal ends the spin loop; then, while the context is still valid, each
  node's `on_shutdown()` (if it has one) runs once, e.g. the controller
  publishes 0 Pa; then `linger`: the nodes are destroyed once every reliable
  reader has acknowledged what their publishers sent (at most STOP_ACK_S; seen
  on a loaded machine: a fixed 0.2 s was not enough for the 0.0 to reach a
  reliable reader), and not before STOP_LINGER_S, which a best-effort reader
  (one that cannot acknowledge) gets to take it;
- a main thread that has not begun its stop STOP_GRACE_S after the signal
  and has not run the Python handler either (blocked in C code) is stood in
  for by the signal thread: on_shutdown(), the linger, the stacks of every
  thread on stderr, all within STOP_STAND_IN_S, then exit 0: the node stopped
  as asked, with its safe value sent (a loaded machine can hold a main thread
  that long too); exit 1 if on_shutdown had not returned by then (a publish
  that blocks in the middleware, reported and left behind); one that runs
  Python (slow, e.g. on a loaded machine, not blocked) gets until
  STOP_BUSY_GRACE_S before the same;
- a process still there STOP_DEADLINE_S after the signal is ended by
  faulthandler's C thread (exit 1; on a loaded machine also one whose
  release of DDS after its safe stop took that long);
- after a stop by a signal the process ends as soon as DDS is released
  (`end_process`: the executor's shutdown, the nodes, the context), without the
  interpreter's teardown; a release still running STOP_EXIT_BY_S after the
  signal (at least STOP_RELEASE_MIN_S after it began) is left behind with a line
  on stderr, and the process exits with its own code; one that holds the GIL in C
  (rclpy's destroy runs the middleware's teardown so) is ended with that code
  from a C timer (arm_exit_timer) EXIT_TIMER_MARGIN_S after the budget.

docs/safety.md ("Stopping") and docs/latency.md give the measurements behind
these times.
"""

import contextlib
import ctypes
import faulthandler
import gc
import os
import signal
import sys
import threading
import time

import rclpy

#: A main thread that has not begun its stop this long after SIGINT/SIGTERM: the signal
#: thread stops the nodes itself [s].
STOP_GRACE_S = 0.3
#: The same for a main thread that ran the Python handler (not blocked, only slow) [s].
STOP_BUSY_GRACE_S = 0.7
#: A process still there this long after SIGINT/SIGTERM is ended by faulthandler [s].
STOP_DEADLINE_S = 2.0
#: After on_shutdown, before the node goes, at least [s] (the module docstring says why).
STOP_LINGER_S = 0.2
#: ... and at most, while a reliable reader has not acknowledged what was published [s].
STOP_ACK_S = 0.8
#: The signal thread's stand-in (on_shutdown and its linger) is given this long, then the
#: process exits whether or not it returned: a publish can block inside the middleware
#: (ros2/rmw#209; seen once on a loaded machine: more than 1.7 s) [s].
STOP_STAND_IN_S = 0.5
#: end_process exits this long before STOP_DEADLINE_S at the latest, releasing DDS or not [s].
STOP_EXIT_MARGIN_S = 0.2
#: After a signal, the release of DDS (executor, nodes, context) may run until this long
#: after it [s] (a bare node on a loaded machine exits in 0.6 s; seen once: a plant's
#: destroy_node held in the middleware for more than 1.4 s) ...
STOP_EXIT_BY_S = 1.0
#: ... and at least this long [s], within STOP_DEADLINE_S less STOP_EXIT_MARGIN_S.
STOP_RELEASE_MIN_S = 0.3
#: Exit codes: 0 stopped by a signal or shut down, 1 failed while running, 2 refused to start.
EXIT_OK, EXIT_FAILED, EXIT_START = 0, 1, 2


class StopSignals:
    """SIGINT/SIGTERM end the node, whatever its main thread is doing.

    A Python signal handler only runs when the main thread executes bytecode:
    while it waits inside C code (a wait of an executor, a middleware call, a
    callback blocked in a wait of its own), the handler is deferred and the
    node cannot stop. The C level of the signal (`signal.set_wakeup_fd`) writes
    a byte at once, so a thread blocked on that byte (no GIL held while it
    waits) sets the stop event and wakes the executor. If the main thread has
    not begun its stop STOP_GRACE_S later (STOP_BUSY_GRACE_S if it ran the
    Python handler: it is not blocked, only slow), that thread does the safe stop
    itself: every node's on_shutdown() (the controller's 0 Pa), the linger,
    the stacks of every thread and one line on stderr, exit 0 (1 if on_shutdown
    did not return within STOP_STAND_IN_S). Last of all, a
    process still there STOP_DEADLINE_S after the signal is ended by
    faulthandler's own C thread (exit 1), which needs no GIL at all.
    """

    def __init__(self, stop: threading.Event, program: str):
        self.stop = stop
        self.program = program
        self.executor = None
        self.nodes = []
        self.received = None
        self.received_s = None   # when the first signal came [s, time.monotonic]
        self.main_stopping = threading.Event()
        self.python_ran = threading.Event()   # the main thread ran the Python handler
        self._previous = {}
        self._wakeup = None
        self._read_fd = self._write_fd = None

    def install(self) -> None:
        """Take SIGINT/SIGTERM and the wake-up fd; outside the main thread nothing changes."""
        try:
            self._read_fd, self._write_fd = os.pipe()
            os.set_blocking(self._write_fd, False)
            self._wakeup = signal.set_wakeup_fd(self._write_fd, warn_on_full_buffer=False)
        except ValueError:  # not the main thread (tests): the caller stops us
            self._close_pipe()
            return
        for sig in (signal.SIGINT, signal.SIGTERM):
            self._previous[sig] = signal.signal(sig, self._handler)
        threading.Thread(target=self._watch, name='stop-signals', daemon=True).start()

    def _handler(self, signum, _frame):
        self.python_ran.set()
        self._stopping(signum)

    def _watch(self) -> None:
        try:
            data = os.read(self._read_fd, 1)
        except OSError:
            return
        if not data:
            return   # restored: the process goes on without us
        self._stopping(data[0])
        if self.main_stopping.wait(STOP_GRACE_S):
            return
        if self.python_ran.is_set() and self.main_stopping.wait(STOP_BUSY_GRACE_S - STOP_GRACE_S):
            return
        self._stop_for_the_main_thread()

    def _stopping(self, signum) -> None:
        if self.received is None:
            self.received, self.received_s = signum, time.monotonic()
            faulthandler.dump_traceback_later(STOP_DEADLINE_S, exit=True)
        self.stop.set()
        executor = self.executor
        if executor is not None:
            with contextlib.suppress(Exception):   # already shut down: nothing to wake
                executor.wake()

    def _stop_for_the_main_thread(self) -> None:
        print(f'{self.program}: the main thread did not stop within {STOP_GRACE_S:g} s of the '
              'signal (blocked in C code); safe stop from the signal thread; where each '
              'thread waits:', file=sys.stderr, flush=True)
        faulthandler.dump_traceback(all_threads=True)
        report = stand_in(list(self.nodes), self.program)
        if report:
            print(report, file=sys.stderr, flush=True)
        for stream in (sys.stdout, sys.stderr):
            with contextlib.suppress(Exception):
                stream.flush()
        os._exit(stand_in_exit_code(report))

    def restore(self) -> None:
        """Give the signals and the wake-up fd back as they were before install()."""
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)
        if self._wakeup is not None:
            signal.set_wakeup_fd(self._wakeup)
        self._close_pipe()

    def _close_pipe(self) -> None:
        if self._write_fd is not None:   # the watcher's read then ends (EOF)
            with contextlib.suppress(OSError):
                os.close(self._write_fd)
        self._write_fd = None


class _Sigevent(ctypes.Structure):
    """struct sigevent of Linux (64 bytes): SIGEV_THREAD's value, function and attributes."""

    _fields_ = [('sigev_value', ctypes.c_void_p), ('sigev_signo', ctypes.c_int),
                ('sigev_notify', ctypes.c_int), ('sigev_notify_function', ctypes.c_void_p),
                ('sigev_notify_attributes', ctypes.c_void_p), ('_pad', ctypes.c_int * 8)]


class _Timespec(ctypes.Structure):
    _fields_ = [('tv_sec', ctypes.c_long), ('tv_nsec', ctypes.c_long)]


class _Itimerspec(ctypes.Structure):
    _fields_ = [('it_interval', _Timespec), ('it_value', _Timespec)]


_SIGEV_THREAD = 2
_CLOCK_MONOTONIC = 1
#: The exit timer fires this long after the release's budget: a release that returns in
#: time, or a Python thread that can still run, ends the process first, with its line [s].
EXIT_TIMER_MARGIN_S = 0.05


def arm_exit_timer(code: int, delay_s: float) -> bool:
    """End the process with `code` delay_s [s] from now, from C: no Python thread is needed.

    A POSIX timer (timer_create, SIGEV_THREAD) whose thread calls _exit(code), its
    argument the timer's value: it fires even while another thread holds the GIL inside
    a C call (rclpy's destroy of a node or context runs the middleware's teardown with
    the GIL held, so a Python thread waiting for it with a timeout cannot run; seen: a
    node ended by the 2 s deadline, exit 1, after its safe stop). stdout and stderr are
    not flushed then: flush them first. False where the C library has no such timer
    (the caller then relies on release_within's timeout and the deadline).
    """
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        create, settime = libc.timer_create, libc.timer_settime
        exit_now = ctypes.cast(libc._exit, ctypes.c_void_p).value
    except (AttributeError, OSError):
        return False
    event = _Sigevent(sigev_value=int(code), sigev_notify=_SIGEV_THREAD,
                      sigev_notify_function=exit_now)
    timer = ctypes.c_void_p()
    if create(_CLOCK_MONOTONIC, ctypes.byref(event), ctypes.byref(timer)) != 0:
        return False
    delay = max(float(delay_s), 1e-3)
    spec = _Itimerspec(it_value=_Timespec(int(delay), int((delay % 1.0) * 1e9)))
    return settime(timer, 0, ctypes.byref(spec), None) == 0


def end_process(code: int, received_s=None, clock=time.monotonic, release=None,
                exit_timer=arm_exit_timer) -> None:
    """After a stop by a signal: release DDS now, then end without the interpreter's teardown.

    The participant goes with the default context (announced to the others,
    as in any clean exit); what the interpreter would do after that (module
    teardown, the middleware's static destructors) takes most of a stop's
    time budget and keeps nothing that matters: the safe value was sent and
    given the linger, logs are flushed here. received_s: when the signal came
    (clock's time); the release then gets release_budget_s, and the process ends
    with `code` without it if it takes longer (held in the middleware, or a loaded
    machine: the peers then drop the participant by its lease) instead of being
    ended by the deadline (exit 1) after a complete safe stop. release: what to
    release (node_main passes the executor's shutdown and the nodes' destruction
    too); the default context's destroy if None. exit_timer (arm_exit_timer) ends
    the process with `code` from C shortly after the budget, for a release that
    holds the GIL (then without the line on stderr).
    """
    release = release or (lambda: rclpy.get_default_context().destroy())
    budget_s = None if received_s is None else release_budget_s(clock() - received_s)
    if budget_s is not None:
        # A release that holds the GIL in C would keep the timeout below from running.
        for stream in (sys.stdout, sys.stderr):
            with contextlib.suppress(Exception):
                stream.flush()
        exit_timer(code, max(budget_s, 0.0) + EXIT_TIMER_MARGIN_S)
    if release_within(release, budget_s):
        gc.collect()
    else:
        print(f'releasing DDS took longer than the {max(budget_s, 0.0):.2f} s left before the '
              'stop deadline: exit without waiting for it', file=sys.stderr, flush=True)
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    os._exit(code)


def release_budget_s(elapsed_s: float) -> float:
    """Return how long the release of DDS may take, elapsed_s after the signal [s].

    Until STOP_EXIT_BY_S after the signal, at least STOP_RELEASE_MIN_S, never beyond
    STOP_DEADLINE_S less STOP_EXIT_MARGIN_S (the deadline would end the process).
    """
    end_s = min(STOP_DEADLINE_S - STOP_EXIT_MARGIN_S,
                max(STOP_EXIT_BY_S, elapsed_s + STOP_RELEASE_MIN_S))
    return end_s - elapsed_s


def release_within(release, budget_s) -> bool:
    """Call release() (errors ignored); in a thread of its own if budget_s is given [s].

    True if it returned (within budget_s, if given).
    """
    def run():
        with contextlib.suppress(Exception):
            release()

    if budget_s is None:
        run()
        return True
    worker = threading.Thread(target=run, name='release-dds', daemon=True)
    worker.start()
    worker.join(max(float(budget_s), 0.0))
    return not worker.is_alive()


def linger(nodes, clock=time.monotonic, sleep=time.sleep, ack_s=STOP_ACK_S) -> float:
    """After on_shutdown: wait until the readers have what the nodes published [s waited].

    Each publisher's wait_for_all_acked (its reliable readers' acknowledgements), within
    ack_s in all; then the rest of STOP_LINGER_S, for a best-effort reader, which
    cannot acknowledge. Not spinning: no callback may publish after the safe value.
    """
    from rclpy.duration import Duration
    start = clock()
    for node in nodes:
        for publisher in list(getattr(node, 'publishers', ())):
            left_s = ack_s - (clock() - start)
            if left_s <= 0.0:
                break
            with contextlib.suppress(Exception):   # destroyed or no such call: no wait
                publisher.wait_for_all_acked(Duration(seconds=left_s))
    rest_s = min(STOP_LINGER_S, ack_s) - (clock() - start)
    if rest_s > 0.0:
        sleep(rest_s)
    return clock() - start


def stand_in_exit_code(report: str) -> int:
    """Return the stand-in's exit code: EXIT_OK after a complete safe stop, else EXIT_FAILED."""
    return EXIT_FAILED if report else EXIT_OK


def stand_in(nodes, program: str, budget_s=STOP_STAND_IN_S, stop=None, wait=None) -> str:
    """Stand in for the main thread: on_shutdown of each node, then the linger, in budget_s.

    They run in a thread of their own, so that a publish blocked in the middleware
    cannot keep the process from ending; returns '' when they finished, else what was
    left undone (for stderr). stop(node) and wait(nodes, ack_s) stand in for safe_stop
    and linger in tests.
    """
    stop = stop or (lambda node: safe_stop(node, program))
    wait = wait or (lambda waited, ack_s: linger(waited, ack_s=ack_s))
    start = time.monotonic()
    stopped = threading.Event()

    def run():
        ran = [stop(node) for node in nodes]
        stopped.set()
        if any(ran):
            wait(nodes, max(0.0, budget_s - (time.monotonic() - start)))

    worker = threading.Thread(target=run, name='stand-in-stop', daemon=True)
    worker.start()
    worker.join(budget_s)
    if not stopped.is_set():
        return (f'{program}: on_shutdown had not returned {budget_s:g} s into the stop (a publish '
                'blocked in the middleware, ros2/rmw#209): exit without it; the pressure '
                "applier's command timeout takes it to 0 Pa")
    return ''


_STOP_LOCK = threading.Lock()


def safe_stop(node, program: str) -> bool:
    """Call node.on_shutdown() once while the context is valid; True if it ran.

    A failure of on_shutdown is reported on stderr, not raised. The main
    thread and the signal thread may both ask: the first one does it.
    """
    on_shutdown = getattr(node, 'on_shutdown', None)
    with _STOP_LOCK:
        if on_shutdown is None or not rclpy.ok() or getattr(node, '_run_node_stopped', False):
            return False
        node._run_node_stopped = True
        try:
            on_shutdown()
        except Exception as exc:  # noqa: BLE001 - the stop itself must complete
            print(f'{program}: on_shutdown failed: {type(exc).__name__}: {exc}', file=sys.stderr,
                  flush=True)
    return True
