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

"""Share test support with every test of the workspace.

Bounded polling, processes that are always stopped, a private ROS domain, scratch
directories.

Where it lives, and why there: `tests/testkit.py`, a plain module beside the
workspace-level tests; no package, and nothing outside the tests imports it.
Both ways the tests run load the top-level conftest.py first, and that puts
`tests/` on sys.path, so every test file writes `from testkit import ...`:

- `python -m pytest` (or `bash scripts/test.sh`) from the top: pytest.ini is
  there, so the top is the rootdir and conftest.py is loaded before any test
  module is collected (--import-mode=importlib changes no sys.path itself).
- `colcon test`: colcon runs `python -m pytest` with the package's source
  directory (src/<pkg>) as the working directory and colcon.meta's
  pytest-args. pytest looks for its ini file upwards from there, finds the
  top pytest.ini, makes the top the rootdir (and the conftest cut-off
  directory), and so loads the same top conftest.py before the package's
  tests.

A package's tests therefore run only inside this workspace (as they already
needed the top conftest's fixtures); test_workspace.py knows `testkit` as the
workspace's test support, not a dependency to declare.

Processes: `start` runs an executable as `ros2 run` would (its own session,
output in a log file, SIGTERM when the test process dies: the runner's own
`ManagedProcess`) and registers it; `stop_process` / `stop_all` escalate
SIGINT (optional), SIGTERM, SIGKILL with timeouts, so a hung child never hangs
a test; the `processes` fixture of conftest.py stops whatever a test started
through it, and at the end of the session `reap` kills anything still
registered.
"""

from __future__ import annotations

import os
import pathlib
import shutil
import signal
import subprocess
import tempfile
import time
import weakref

WORKSPACE = pathlib.Path(__file__).resolve().parents[1]
TESTS = WORKSPACE / 'tests'
FASTDDS_PROFILE = WORKSPACE / 'src' / 'actuator_bringup' / 'config' / 'fastdds_shm.xml'


# ---- waiting -------------------------------------------------------------------------------
def wait_for(condition, timeout_s: float, spin=None, period_s: float = 0.01):
    """Poll `condition()` until true or `timeout_s` passes; returns its last value.

    `spin`, when given, is called between polls (e.g. `lambda:
    executor.spin_once(timeout_sec=0.01)`), so callbacks run while waiting.
    The timeout is an upper bound for a busy machine, never the expected time.
    """
    deadline = time.monotonic() + timeout_s
    while True:
        value = condition()
        if value or time.monotonic() >= deadline:
            return value
        if spin is not None:
            spin()
        else:
            time.sleep(period_s)


def spinner(executor, timeout_sec: float = 0.01):
    """Return the `spin` argument of wait_for for an rclpy executor."""
    return lambda: executor.spin_once(timeout_sec=timeout_sec)


def spin_until(executor, condition, timeout_s: float):
    """wait_for with `executor` spun between polls."""
    return wait_for(condition, timeout_s, spin=spinner(executor))


def spin_for(executor, duration_s: float) -> None:
    """Keep `executor` spinning for `duration_s`: a recording window, not a wait for a state."""
    wait_for(lambda: False, duration_s, spin=spinner(executor))


# ---- a private ROS domain ------------------------------------------------------------------
def reserve_domain():
    """(ROS_DOMAIN_ID as text, reservation): a domain no other participant on this host uses.

    The experiment runner's own choice (actuator_bringup.isolation: ports seen
    in /proc/net/udp and /dev/shm, reserved by an abstract socket that lives as
    long as the reservation object), so two test sessions, or a session and a
    runner, never share a domain. Without the workspace on the path (a bare
    checkout): 1 + pid % 100 and no reservation.
    """
    try:
        from actuator_bringup.isolation import choose_domain
    except ImportError:
        return str(1 + os.getpid() % 100), None
    domain_id, reservation = choose_domain()
    return str(domain_id), reservation


def clean_dead_shm() -> int:
    """Remove the Fast DDS shared-memory files of dead participants; return how many went.

    What every runner start does (actuator_bringup.cleanup; files of living participants
    are kept), so a session does not start among stale, locked ports (0 without it).
    """
    try:
        from actuator_bringup.cleanup import clean_shm
        return len(clean_shm().removed)
    except Exception:  # noqa: BLE001 - best effort: a bare checkout, another OS
        return 0


def isolate_dds(environ, domain_id: str) -> None:
    """Put `environ` (os.environ for the session) on `domain_id`, localhost discovery only.

    With the shared-memory Fast DDS profile that carries camera frames between processes.
    """
    environ['ROS_DOMAIN_ID'] = str(domain_id)
    environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    environ.pop('ROS_LOCALHOST_ONLY', None)
    if FASTDDS_PROFILE.exists():
        environ['FASTRTPS_DEFAULT_PROFILES_FILE'] = str(FASTDDS_PROFILE)


# ---- processes -----------------------------------------------------------------------------
_STARTED = weakref.WeakSet()     # every Popen started or adopted here, for reap()


def adopt(process):
    """Register a Popen (or ManagedProcess) started elsewhere so that reap() covers it."""
    _STARTED.add(getattr(process, 'proc', process))
    return process


def start(argv, log_path, env=None, name=None):
    """Start `argv` as the runner starts a node, and register it.

    As actuator_bringup.processes.ManagedProcess does: own session, output to `log_path`,
    SIGTERM if this process dies.
    """
    from actuator_bringup.processes import ManagedProcess
    log_path = pathlib.Path(log_path)
    proc = ManagedProcess(name or log_path.stem, argv,
                          dict(os.environ) if env is None else env, log_path)
    return adopt(proc)


def stop_process(process, timeout_s: float = 10.0, interrupt: bool = False):
    """Stop a Popen or ManagedProcess: SIGINT (if `interrupt`), SIGTERM, then SIGKILL.

    Each stage waits up to `timeout_s`. Returns the exit code; safe on one that already
    ended.
    """
    return stop_all([process], timeout_s, interrupt)[0]


def stop_all(processes, timeout_s: float = 10.0, interrupt: bool = True) -> list:
    """Stop several at once: each stage goes to all still running, then waits for them.

    SIGINT first if `interrupt` (Ctrl-C, as a launch sends it), SIGTERM, SIGKILL. Returns
    their exit codes in order.
    """
    from actuator_ros_utils.processes import escalate
    popens = [getattr(p, 'proc', p) for p in processes]
    stages = ((signal.SIGINT, timeout_s),) if interrupt else ()
    stages += ((signal.SIGTERM, timeout_s), (signal.SIGKILL, timeout_s))
    escalate(popens, stages)
    for proc in processes:
        close_log = getattr(proc, 'close_log', None)
        if close_log is not None:
            close_log()
    return [p.poll() for p in popens]


def longest_gap_s(times_s) -> float:
    """Return the longest interval between consecutive arrival times [s] (0 for fewer than 2)."""
    times_s = list(times_s)
    return max((b - a for a, b in zip(times_s, times_s[1:])), default=0.0)


def send_until(send, done, wait, timeout_s: float, every_s: float = 1.0) -> list:
    """Call send() at once and again every every_s until done(); the send times [s, monotonic].

    For a one-shot trigger to a fresh process: our writer can see its reader before that
    reader has matched our writer, and a volatile reader drops what came before.
    wait(condition, timeout_s) polls (wait_for, or a probe's spin_until); an empty list
    was never returned: at least one send happens unless done() holds at once. The caller
    asserts done() afterwards.
    """
    sends = []

    def condition():
        if done():
            return True
        now = time.monotonic()
        if not sends or now - sends[-1] >= every_s:
            sends.append(now)
            send()
        return False
    wait(condition, timeout_s)
    return sends


def stopped_cleanly(code, output: str) -> bool:
    """Tell whether a node stopped by SIGINT/SIGTERM ended as the stop contract allows.

    Exit 0; or exit 1 from the stop deadline (faulthandler's "Timeout" dump,
    actuator_ros_utils.stop_signals) while the process was already releasing DDS
    after its safe stop (end_process in that dump): a loaded machine can make that
    teardown outlast STOP_DEADLINE_S, and the deadline is what ends it then.
    """
    if code == 0:
        return True
    marker = 'Timeout (0:00:'
    return code == 1 and marker in output and 'in end_process' in output.rpartition(marker)[2]


def reap() -> list:
    """Kill every registered process still running; the argv of each (a test that left one)."""
    left = [p for p in list(_STARTED) if p.poll() is None]
    for proc in left:
        try:
            proc.kill()
            proc.wait(timeout=10.0)
        except (OSError, subprocess.TimeoutExpired):
            pass
    return [getattr(p, 'args', '?') for p in left]


class Processes:
    """Hold the processes of one test.

    `start` registers, `stop_all` (the fixture's teardown) stops every one still running,
    `output` gives each log's tail for an assertion text.
    """

    def __init__(self, log_dir):
        self.log_dir = pathlib.Path(log_dir)
        self.started = []

    def start(self, name, argv, env=None):
        proc = start(argv, self.log_dir / f'{name}.log', env=env, name=name)
        self.started.append(proc)
        return proc

    def stop_all(self, timeout_s: float = 10.0):
        return stop_all([p for p in self.started if p.running()], timeout_s)

    def output(self, chars: int = 2000) -> str:
        return '\n'.join(f'--- {p.name}:\n{log_tail(p.log_path, chars)}' for p in self.started)


def wait_for_output(proc, text: str, timeout_s: float) -> bool:
    """Wait until `text` appears in a ManagedProcess's log (False on timeout or exit)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            if text in proc.log_path.read_text(errors='replace'):
                return True
        except OSError:
            pass
        if not proc.running():
            return False
        time.sleep(0.05)
    return False


def log_tail(path, chars: int = 2000) -> str:
    """Return the last `chars` characters of a log file ('' if there is none)."""
    try:
        return pathlib.Path(path).read_text(errors='replace')[-chars:]
    except OSError:
        return ''


# ---- scratch directories -------------------------------------------------------------------
def scratch_dir(prefix: str, parent=None) -> pathlib.Path:
    """Make a new directory (e.g. under /dev/shm for shared-memory tests).

    Remove it with remove_tree. For ordinary files pytest's tmp_path is the place.
    """
    return pathlib.Path(tempfile.mkdtemp(prefix=prefix, dir=parent))


def remove_tree(path) -> None:
    shutil.rmtree(path, ignore_errors=True)


def copy_tree(source, target) -> pathlib.Path:
    """Copy a data directory (a bag, a workspace file set) privately, for a test to change."""
    shutil.copytree(source, target, dirs_exist_ok=True)
    return pathlib.Path(target)
