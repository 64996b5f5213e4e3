"""The `main()` every node of the project shares: clean start-up errors, safe stops.

Start-up: every error (a bad `--ros-args` part, a params file that is not
there or not YAML, a parameter the node refuses or does not know) ends in one
line on stderr and exit code 2, never a traceback.

Stopping: rclpy's own signal handlers shut the context down as soon as
SIGINT or SIGTERM arrives, so a node could no longer publish its safe value.
run_node therefore installs its own handlers: a signal only ends the spin
loop; then, while the context is still valid, the node's `on_shutdown()` (if
it has one) runs, e.g. the controller publishes 0 Pa; then, STOP_LINGER_S
later, the node is destroyed and rclpy shut down. The linger lets the
readers take what on_shutdown published: a shared-memory sample whose
writer's participant is gone before the reader took it is dropped, and a
best-effort reader (the plant) never asks again. Measured on the loaded
2-core machine with the run_node test node (its 0.0 after SIGINT), 40
stops per executor: without the linger 5 (single-threaded) and 1 (events)
final values were lost, with 0.2 s none of 80. The spin loop wakes at least
every `STOP_POLL_S` to notice a signal (Python runs signal handlers between
bytecodes, not inside rcl_wait). A signal does not depend on that wake-up:
its C-level byte (`signal.set_wakeup_fd`) wakes a thread of ours, which sets
the stop and wakes the executor; if the main thread has not begun its stop
STOP_GRACE_S later (blocked in C code), that thread calls on_shutdown() itself
(the 0 Pa), prints where every thread waits and ends the process (exit 1);
and a process still there STOP_DEADLINE_S after the signal is ended by
faulthandler's C thread (exit 1). After a stop by a signal the process ends at once
once DDS is released (`_end_process`): the interpreter's own teardown took
0.6-1.0 s per process with four nodes stopping together under a /clock and
foreign traffic, so that the nodes took 0.4-2.3 s to exit; now 0.08-0.76 s
(tests/test_safety_limits.py).

Executor: rclpy's EventsExecutor (`rclpy.experimental`, its C++ executor)
where this rclpy has it, else the SingleThreadedExecutor. The
SingleThreadedExecutor builds its wait set anew in Python on every
spin_once and wakes twice per message (its guard condition fires after each
callback); the EventsExecutor hands the middleware's events to the callbacks
from C++ without a wait set. Measured with benchmarks/latency_trace.py and
bench_latency.py (issue 10): the controller's CPU time per frame halves and
every hop gets shorter (figures in docs/BENCHMARKS.md). The signal wake-up
stays: spin_once(STOP_POLL_S) returns at least every STOP_POLL_S.
`ACTUATOR_ROS_EXECUTOR=single` in the environment brings the
SingleThreadedExecutor back (to rule the executor out when something
behaves oddly); a value other than `events` or `single` refuses to start.

A process that uses OpenCV runs it on one thread (unless
OPENCV_FOR_THREADS_NUM says otherwise): per frame the plant and the
estimator work on small regions, where OpenCV's worker thread costs more
CPU than it saves (estimator 600 -> 350 us per frame, a noisy plant render
1.55 -> 0.95 ms, the same wall time) and, on a busy machine, waits for a
core.

Every node process also gets `tune_malloc_for_frames()`: glibc would
otherwise hand each freed camera-frame buffer back to the OS and fault its
pages in again for the next frame (measured in benchmarks/bench_image_cdr.py).
"""

import contextlib
import faulthandler
import gc
import os
import signal
import sys
import tempfile
import threading
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions

from .image_cdr import tune_malloc_for_frames
from .parameters import exit_if_help
from .ros_args import check_ros_arguments, rcl_error_text

STOP_POLL_S = 0.1
#: A main thread that has not begun its stop this long after SIGINT/SIGTERM: the signal
#: thread stops the nodes itself [s].
STOP_GRACE_S = 0.3
#: A process still there this long after SIGINT/SIGTERM is ended by faulthandler [s].
STOP_DEADLINE_S = 2.0
#: After on_shutdown, before the node goes [s] (the module docstring says why).
STOP_LINGER_S = 0.2
#: Environment variable naming the executor of a node process (EXECUTORS).
EXECUTOR_ENV = 'ACTUATOR_ROS_EXECUTOR'
EXECUTORS = ('events', 'single')
#: Exit codes: 0 stopped by a signal or shut down, 1 failed while running, 2 refused to start.
EXIT_OK, EXIT_FAILED, EXIT_START = 0, 1, 2


@contextlib.contextmanager
def _stderr_held():
    """Hold what C code writes to fd 2 (rcl's own error log) until we know if it matters.

    Yields a list; the caller appends True to drop the held text (when it
    prints its own one-line error instead), otherwise it is written out.
    """
    drop = []
    try:
        saved = os.dup(2)
    except OSError:  # no stderr at all: nothing to hold
        yield drop
        return
    with tempfile.TemporaryFile() as held:
        sys.stderr.flush()
        os.dup2(held.fileno(), 2)
        try:
            yield drop
        finally:
            sys.stderr.flush()
            os.dup2(saved, 2)
            os.close(saved)
            if not drop:
                held.seek(0)
                text = held.read()
                if text:
                    os.write(2, text)


def _one_line(exc: BaseException) -> str:
    text = ' '.join(str(exc).split()) or type(exc).__name__
    if isinstance(exc, (OSError, KeyError, LookupError)) and type(exc).__name__ not in text:
        text = f'{type(exc).__name__}: {text}'
    return text


def _refuse(program: str, reason: str) -> int:
    print(f'{program}: {reason}', file=sys.stderr, flush=True)
    return EXIT_START


class _StopSignals:
    """SIGINT/SIGTERM end the node, whatever its main thread is doing.

    A Python signal handler only runs when the main thread executes bytecode:
    while it waits inside C code (a wait of an executor, a middleware call, a
    callback blocked in a wait of its own), the handler is deferred and the
    node cannot stop. The C level of the signal (`signal.set_wakeup_fd`) writes
    a byte at once, so a thread blocked on that byte (no GIL held while it
    waits) sets the stop event and wakes the executor. If the main thread has
    not begun its stop STOP_GRACE_S later, that thread does the safe stop
    itself: every node's on_shutdown() (the controller's 0 Pa), the linger,
    the stacks of every thread and one line on stderr, exit 1. Last of all, a
    process still there STOP_DEADLINE_S after the signal is ended by
    faulthandler's own C thread (exit 1), which needs no GIL at all.
    """

    def __init__(self, stop: threading.Event, program: str):
        self.stop = stop
        self.program = program
        self.executor = None
        self.nodes = []
        self.received = None
        self.main_stopping = threading.Event()
        self._previous = {}
        self._wakeup = None
        self._read_fd = self._write_fd = None

    def install(self) -> None:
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
        self._stopping(signum)

    def _watch(self) -> None:
        try:
            data = os.read(self._read_fd, 1)
        except OSError:
            return
        if not data:
            return   # restored: the process goes on without us
        self._stopping(data[0])
        if not self.main_stopping.wait(STOP_GRACE_S):
            self._stop_for_the_main_thread()

    def _stopping(self, signum) -> None:
        if self.received is None:
            self.received = signum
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
        stopped = [_safe_stop(node, self.program) for node in list(self.nodes)]
        if any(stopped):
            time.sleep(STOP_LINGER_S)
        for stream in (sys.stdout, sys.stderr):
            with contextlib.suppress(Exception):
                stream.flush()
        os._exit(EXIT_FAILED)

    def restore(self) -> None:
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


def executor_choice(environ=None) -> str:
    """'events' or 'single' from EXECUTOR_ENV (default 'events'); ValueError names the choices."""
    value = (os.environ if environ is None else environ).get(EXECUTOR_ENV, '') or 'events'
    if value not in EXECUTORS:
        raise ValueError(f'{EXECUTOR_ENV}={value!r} is not one of: {", ".join(EXECUTORS)}')
    return value


def make_executor(choice: str, context=None):
    """The executor for `choice`; 'events' falls back to single-threaded on an older rclpy."""
    if choice == 'events':
        try:
            from rclpy.experimental import EventsExecutor
        except ImportError:  # an rclpy without it (Jazzy before 7.1.4)
            pass
        else:
            return EventsExecutor(context=context)
    return SingleThreadedExecutor(context=context)


def one_opencv_thread() -> bool:
    """Run OpenCV on one thread if this process imported it (True if set); no import here."""
    cv2 = sys.modules.get('cv2')
    if cv2 is None or 'OPENCV_FOR_THREADS_NUM' in os.environ:
        return False
    cv2.setNumThreads(1)
    return True


def run_node(node_factory, program: str, summary: str, specs, args=None) -> int:
    """Answer --help, start rclpy, spin `node_factory()`, stop safely; the exit code.

    The factory returns one node or a list of nodes, which then share the
    process's executor (one thread); at the stop each one's on_shutdown()
    runs in the list's order. A factory that fails must destroy the nodes it
    made before it raises.
    """
    argv = sys.argv if args is None else args
    exit_if_help(argv, program, summary, specs)
    reason = check_ros_arguments(argv)
    if reason:
        return _refuse(program, reason)
    try:
        choice = executor_choice()
    except ValueError as exc:
        return _refuse(program, str(exc))
    # Frames cross rclpy as frame-sized buffers: keep freed ones mapped (image_cdr explains).
    tune_malloc_for_frames()
    stop = threading.Event()
    signals = _StopSignals(stop, program)
    signals.install()   # before rclpy and the nodes: a signal during start-up stops too
    try:
        with _stderr_held() as drop:
            try:
                rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
            except Exception:
                drop.append(True)
                raise
    except Exception as exc:  # noqa: BLE001 - RCLError, UnknownROSArgsError, ...
        signals.restore()
        return _refuse(program, rcl_error_text(exc))
    nodes, executor = [], None
    code = EXIT_OK
    try:
        try:
            made = node_factory()
        except Exception as exc:  # noqa: BLE001 - any refusal at start-up is one line
            return _refuse(program, _one_line(exc))
        nodes = list(made) if isinstance(made, (list, tuple)) else [made]
        one_opencv_thread()  # after the factory: the node's modules have imported cv2 by now
        executor = make_executor(choice)
        for node in nodes:
            executor.add_node(node)
        signals.executor, signals.nodes = executor, nodes
        while not stop.is_set() and rclpy.ok():
            executor.spin_once(timeout_sec=STOP_POLL_S)
    except KeyboardInterrupt:
        pass
    except Exception as exc:  # noqa: BLE001
        if rclpy.ok():
            print(f'{program}: stopped by an error: {type(exc).__name__}: {exc}',
                  file=sys.stderr, flush=True)
            code = EXIT_FAILED
    finally:
        signals.main_stopping.set()
        stopped = [_safe_stop(node, program) for node in nodes]  # in the factory's order
        if any(stopped):
            time.sleep(STOP_LINGER_S)  # not spinning: no callback may publish after the safe value
        signals.executor = None
        if executor is not None:
            executor.shutdown(timeout_sec=1.0)
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
        signals.restore()
    if signals.received is not None:
        _end_process(code)
    faulthandler.cancel_dump_traceback_later()
    return code


def _end_process(code: int) -> None:
    """After a stop by a signal: release DDS now, then end without the interpreter's teardown.

    The participant goes with the default context (announced to the others,
    as in any clean exit); what the interpreter would do after that (module
    teardown, the middleware's static destructors) took 0.6-1.0 s per
    process with four nodes stopping at once on the loaded 2-core machine,
    most of a 1 s stop budget, and keeps nothing that matters: the safe value
    was sent and acknowledged by the linger, logs are flushed here.
    """
    with contextlib.suppress(Exception):
        rclpy.get_default_context().destroy()
    gc.collect()
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    os._exit(code)


_STOP_LOCK = threading.Lock()


def _safe_stop(node, program: str) -> bool:
    """Call node.on_shutdown() once while the context is valid (True if it ran); failures
    reported. The main thread and the signal thread may both ask: the first one does it."""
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
