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

"""The `main()` every node of the project shares: clean start-up errors, safe stops.

Start-up: every error (a bad `--ros-args` part, a params file that is not
there or not YAML, a parameter the node refuses or does not know, an unknown
ACTUATOR_ROS_EXECUTOR) ends in one line on stderr and exit code 2, never a
traceback. Running: an error that escapes a callback ends the node with one
line on stderr and exit code 1. Stopping: see `stop_signals` (the node's
`on_shutdown()` runs while it can still publish, with either executor).

The concerns live in their own modules: `stop_signals` (SIGINT/SIGTERM and
the safe stop), `stderr_hold` (rcl's own log during rclpy.init),
`executor_choice` (the executor) and `process_tuning` (malloc, OpenCV
threads); run_node puts them in order.
"""

import faulthandler
import sys
import threading

import rclpy
from rclpy.signals import SignalHandlerOptions

from .executor_choice import executor_choice, make_executor
from .parameters import exit_if_help
from .process_tuning import one_opencv_thread, tune_malloc_for_frames
from .ros_args import check_ros_arguments, rcl_error_text
from .stderr_hold import stderr_held
from .stop_signals import (EXIT_FAILED, EXIT_OK, EXIT_START, StopSignals, end_process, linger,
                           safe_stop)

#: The spin loop wakes at least this often to notice a stop [s].
STOP_POLL_S = 0.1


def one_line(exc: BaseException) -> str:
    """Return the exception as one line of text, its type named where the text is unclear."""
    text = ' '.join(str(exc).split()) or type(exc).__name__
    if isinstance(exc, (OSError, KeyError, LookupError)) and type(exc).__name__ not in text:
        text = f'{type(exc).__name__}: {text}'
    return text


def refuse(program: str, reason: str) -> int:
    """Print `program: reason` on stderr; the exit code of a refused start."""
    print(f'{program}: {reason}', file=sys.stderr, flush=True)
    return EXIT_START


def init_rclpy(args) -> str:
    """rclpy.init without rclpy's signal handlers; '' or why it failed (rcl's log dropped)."""
    try:
        with stderr_held() as drop:
            try:
                rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
            except Exception:
                drop.append(True)
                raise
    except Exception as exc:  # noqa: BLE001 - RCLError, UnknownROSArgsError, ...
        return rcl_error_text(exc)
    return ''


def _spin(executor, stop: threading.Event) -> None:
    while not stop.is_set() and rclpy.ok():
        executor.spin_once(timeout_sec=STOP_POLL_S)


def _stop_nodes(nodes, executor, program: str, signals: StopSignals) -> None:
    """Safe stop in the factory's order and linger; without a signal, release and restore.

    After a signal the release (executor, nodes, rclpy, the context) is end_process's,
    bounded: a destroy_node held in the middleware must not hold the exit.
    """
    signals.main_stopping.set()
    stopped = [safe_stop(node, program) for node in nodes]
    if any(stopped):
        linger(nodes)   # not spinning: no callback may publish after the safe value
    signals.executor = None
    if signals.received is None:
        _release(nodes, executor)
        signals.restore()


def _release(nodes, executor, context_too: bool = False) -> None:
    """Shut the executor down, destroy the nodes, shut rclpy down (and destroy its context)."""
    if executor is not None:
        executor.shutdown(timeout_sec=1.0)
    for node in nodes:
        node.destroy_node()
    rclpy.try_shutdown()
    if context_too:
        rclpy.get_default_context().destroy()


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
        return refuse(program, reason)
    try:
        choice = executor_choice()
    except ValueError as exc:
        return refuse(program, str(exc))
    tune_malloc_for_frames()
    stop = threading.Event()
    signals = StopSignals(stop, program)
    signals.install()   # before rclpy and the nodes: a signal during start-up stops too
    reason = init_rclpy(args)
    if reason:
        signals.restore()
        return refuse(program, reason)
    nodes, executor = [], None
    code = EXIT_OK
    try:
        try:
            made = node_factory()
        except Exception as exc:  # noqa: BLE001 - any refusal at start-up is one line
            return refuse(program, one_line(exc))
        nodes = list(made) if isinstance(made, (list, tuple)) else [made]
        one_opencv_thread()  # after the factory: the node's modules have imported cv2 by now
        executor = make_executor(choice)
        for node in nodes:
            executor.add_node(node)
        signals.executor, signals.nodes = executor, nodes
        _spin(executor, stop)
    except KeyboardInterrupt:
        pass
    except Exception as exc:  # noqa: BLE001
        if rclpy.ok():
            print(f'{program}: stopped by an error: {type(exc).__name__}: {exc}',
                  file=sys.stderr, flush=True)
            code = EXIT_FAILED
    finally:
        _stop_nodes(nodes, executor, program, signals)
    if signals.received is not None:
        end_process(code, signals.received_s,
                    release=lambda: _release(nodes, executor, context_too=True))
    faulthandler.cancel_dump_traceback_later()
    return code
