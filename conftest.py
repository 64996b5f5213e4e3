"""Test-wide set-up shared by every package's tests.

DDS is shared by every process on the machine, so the whole test session gets
its own ROS_DOMAIN_ID and stays on localhost; processes that tests start
inherit this environment. The Fast DDS profile with a large shared-memory
segment is used so that camera frames cross process boundaries intact.

The support module (tests/testkit.py, its docstring says why it lives there)
is put on sys.path here; `python -m pytest` from the top and `colcon test` both
load this file first.

Lanes. `process` marks a test that starts an executable of the workspace (or
a Python child) or talks over DDS; `node` (in-process rclpy: still DDS
discovery and delivery, only within one process) counts as `process` too and
gets that marker at collection. The fast lane, `-m "not process"` (what
`bash scripts/test.sh --fast` runs), depends on no process start and no DDS
timing. That is enforced, not hoped for: in a test without the marker,
initialising an rclpy Context or starting such a child fails the test with a
message naming the marker.
"""

import os
import pathlib
import signal
import sys

import pytest

WORKSPACE = pathlib.Path(__file__).resolve().parent
if str(WORKSPACE / 'tests') not in sys.path:
    sys.path.insert(0, str(WORKSPACE / 'tests'))

import testkit  # noqa: E402
from testkit import wait_for  # noqa: E402,F401  (kept importable from conftest)

# A session started with SIGINT ignored (a background job of a shell without job control,
# `cmd &` in a script) hands that to every child, and a Python child then installs no
# KeyboardInterrupt: tests that stop a child with SIGINT would see it ignored. The default
# handler here makes the children's SIGINT their default again.
if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)
testkit.clean_dead_shm()
_DOMAIN_ID, _DOMAIN_RESERVATION = testkit.reserve_domain()
testkit.isolate_dds(os.environ, _DOMAIN_ID)


# ---- the process marker, enforced ----------------------------------------------------------
_GUARD = {'item': None}   # the unmarked test running now (None: no guard), for every thread
_PROJECT_DIRS = tuple(str(WORKSPACE / d) + os.sep for d in ('install', 'build', 'src',
                                                              'scripts'))


class MissingProcessMarker(RuntimeError):
    pass


def _unmarked():
    return _GUARD['item']


def _refuse(what):
    item = _unmarked()
    raise MissingProcessMarker(
        f'{item.nodeid} {what} but is not marked: add @pytest.mark.process (or '
        '`pytestmark = pytest.mark.process`), so that the fast lane leaves it out')


def _is_project_child(executable, args) -> bool:
    argv = [os.fsdecode(a) for a in (args if isinstance(args, (list, tuple)) else [args])]
    program = os.fsdecode(executable) if executable else (argv[0] if argv else '')
    words = [program, *argv[:3]]
    if any(os.path.abspath(w).startswith(_PROJECT_DIRS) for w in words if os.sep in w):
        return True
    name = os.path.basename(program)
    return name.startswith('python') or name in ('ros2', 'ros2_run') or \
        os.path.realpath(program) == os.path.realpath(sys.executable)


def _audit(event, args):
    if _unmarked() is None:
        return
    if event == 'subprocess.Popen':
        executable, argv = args[0], args[1]
        if _is_project_child(executable, argv):
            _refuse(f'starts {argv!r}')
    elif event == 'os.system':
        command = os.fsdecode(args[0])
        if _is_project_child(None, command.split()):
            _refuse(f'runs {command!r}')
    elif event == 'os.posix_spawn':
        if _is_project_child(args[0], args[1]):
            _refuse(f'spawns {args[1]!r}')


def _guard_rclpy():
    try:
        from rclpy.context import Context
    except ImportError:
        return
    original = Context.init

    def init(self, *args, **kwargs):
        if _unmarked() is not None:
            _refuse('initialises rclpy (DDS)')
        return original(self, *args, **kwargs)
    init.__doc__ = original.__doc__
    Context.init = init


def pytest_configure(config):
    sys.addaudithook(_audit)
    _guard_rclpy()


def pytest_collection_modifyitems(config, items):
    for item in items:
        if item.get_closest_marker('node') and not item.get_closest_marker('process'):
            item.add_marker(pytest.mark.process)
    # Modules with process tests first (stable: each module keeps its order): xdist's
    # loadscope hands out whole modules in this order, so the long ones start first and the
    # short pure ones fill the workers' tails instead of one long module ending the run.
    slow = {item.path for item in items if item.get_closest_marker('process')}
    items.sort(key=lambda item: item.path not in slow)


@pytest.hookimpl(wrapper=True)
def pytest_runtest_protocol(item, nextitem):
    _GUARD['item'] = None if item.get_closest_marker('process') else item
    try:
        return (yield)
    finally:
        _GUARD['item'] = None


def pytest_sessionfinish(session, exitstatus):
    left = testkit.reap()
    if left:
        print(f'\nconftest: killed {len(left)} process(es) a test left running: {left}',
              file=sys.stderr)


# ---- fixtures ------------------------------------------------------------------------------
@pytest.fixture
def ros_context():
    """Yield a private, initialised rclpy Context and a SingleThreadedExecutor on it.

    Yields (context, executor, spin_until) where spin_until(condition,
    timeout_s) spins the executor until condition() holds.
    """
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    context = rclpy.Context()
    rclpy.init(context=context)
    executor = SingleThreadedExecutor(context=context)

    def spin_until(condition, timeout_s=10.0):
        return testkit.spin_until(executor, condition, timeout_s)

    try:
        yield context, executor, spin_until
    finally:
        # shutdown() empties the executor's node list: take it first, so every node a test
        # added is destroyed (a leftover keeps its name's /rosout registration).
        nodes = list(executor.get_nodes())
        executor.shutdown()
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown(context=context)


@pytest.fixture
def wait():
    """Return the bounded poll `wait_for(condition, timeout_s, spin=None)`."""
    return testkit.wait_for


@pytest.fixture
def processes(tmp_path):
    """Yield a testkit.Processes logging into tmp_path.

    Whatever the test starts through it is stopped (SIGINT, SIGTERM, SIGKILL)
    when the test ends, however it ends.
    """
    group = testkit.Processes(tmp_path)
    try:
        yield group
    finally:
        group.stop_all()
