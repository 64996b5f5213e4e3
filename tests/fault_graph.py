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

"""The fault suite's side of the graph: node processes as `ros2 run` starts them, a probe node.

Used by tests/test_faults.py. `NodeProcess` starts one executable (resolved
as `ros2 run` resolves it) with its log in a file and sends it signals;
`Probe` is a node of the test in a private rclpy context that records what
arrives, with the arrival time on the steady clock (the clock the test's
signal times are taken on), and waits for conditions with a deadline.
Subscriptions are best effort with a deep queue: best effort matches any
publisher, and the queue keeps every sample through a stall of a loaded machine.
"""

import contextlib
import subprocess
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

from actuator_ros_utils.executables import resolve_executable
import testkit


def _probe_qos(reliability) -> QoSProfile:
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=200, reliability=reliability)


PROBE_QOS = _probe_qos(ReliabilityPolicy.BEST_EFFORT)
#: For a test whose verdict is one message (the 0 Pa at a stop): a best-effort reader may drop
#: it on a loaded machine; a reliable one is resent to, and the stop's linger waits for its ack.
RELIABLE_PROBE_QOS = _probe_qos(ReliabilityPolicy.RELIABLE)


def node_argv(package: str, executable: str, *ros_args) -> list:
    """`ros2 run package executable --ros-args ...` as an argv."""
    argv = [resolve_executable(package, executable)]
    return argv + ['--ros-args', *ros_args] if ros_args else argv


class NodeProcess:
    """One node executable; its output goes to `<log_dir>/<name>.log`."""

    def __init__(self, name: str, argv: list, log_dir):
        self.name, self.argv = name, argv
        self.log_path = log_dir / f'{name}.log'
        self.process = None
        self.started_s = None
        self.starts = 0

    @property
    def alive(self) -> bool:
        return self.process is not None and self.process.poll() is None

    def start(self) -> 'NodeProcess':
        with open(self.log_path, 'a') as log:
            log.write(f'--- start {self.starts + 1}: {" ".join(self.argv)}\n')
            log.flush()
            self.process = testkit.adopt(subprocess.Popen(
                self.argv, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL))
        self.started_s, self.starts = time.monotonic(), self.starts + 1
        return self

    def send(self, sig: int) -> float:
        """Send `sig`; the steady-clock time it was sent."""
        sent_s = time.monotonic()
        self.process.send_signal(sig)
        return sent_s

    def wait(self, timeout_s: float = 20.0) -> int:
        return self.process.wait(timeout=timeout_s)

    def output(self) -> str:
        return self.log_path.read_text(errors='replace') if self.log_path.exists() else ''


class Samples(list):
    """(arrival time [s, steady clock], value) pairs in arrival order; `subscription`."""

    subscription = None

    def values(self, after_s=float('-inf')):
        return [v for t, v in self if t > after_s]

    def last(self, default=None):
        return self[-1][1] if self else default

    def first_time(self, predicate, after_s=float('-inf')):
        """Arrival time of the first sample after `after_s` whose value satisfies `predicate`."""
        return next((t for t, v in self if t > after_s and predicate(v)), None)


class Probe:
    """The test's node in its own rclpy context; records topics into `Samples`.

    One probe serves a whole test module (one DDS participant for the test process): what
    `record`, `publisher` and `timer` create inside `with probe.scope():` is destroyed when
    the block ends.
    """

    def __init__(self, name: str):
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.node = rclpy.create_node(name, context=self.context)
        self.executor.add_node(self.node)
        self._owned = []  # (kind, entity) in creation order

    def _own(self, kind, entity):
        self._owned.append((kind, entity))
        return entity

    @contextlib.contextmanager
    def scope(self):
        mark = len(self._owned)
        try:
            yield self
        finally:
            while len(self._owned) > mark:
                kind, entity = self._owned.pop()
                getattr(self.node, f'destroy_{kind}')(entity)

    def record(self, msg_type, topic: str, value=lambda msg: msg.data, raw=False,
               qos=PROBE_QOS) -> Samples:
        samples = Samples()
        samples.subscription = self._own('subscription', self.node.create_subscription(
            msg_type, topic, lambda msg: samples.append((time.monotonic(), value(msg))),
            qos, raw=raw))
        return samples

    def publisher(self, msg_type, topic: str, qos):
        return self._own('publisher', self.node.create_publisher(msg_type, topic, qos))

    def timer(self, period_s: float, callback):
        return self._own('timer', self.node.create_timer(period_s, callback))

    def spin_until(self, condition, timeout_s: float):
        """Spin until `condition()` is true or `timeout_s` passes; its last value."""
        return testkit.spin_until(self.executor, condition, timeout_s)

    def spin_for(self, duration_s: float) -> None:
        """Keep receiving for `duration_s` (the window a test records, not a wait for a state)."""
        testkit.spin_for(self.executor, duration_s)

    def set_parameters(self, node_name: str, **values) -> None:
        """Set parameters of a running node through its parameter service; all must succeed."""
        from rclpy.parameter import Parameter
        from rclpy.parameter_client import AsyncParameterClient
        client = AsyncParameterClient(self.node, node_name)
        assert self.spin_until(client.services_are_ready, 30.0), f'no parameters on {node_name}'
        future = client.set_parameters([Parameter(k, value=v) for k, v in values.items()])
        assert self.spin_until(future.done, 20.0), f'set_parameters on {node_name} timed out'
        results = future.result().results
        assert all(r.successful for r in results), [r.reason for r in results]

    def subscribers(self, topic: str) -> set:
        return {i.node_name for i in self.node.get_subscriptions_info_by_topic(topic)}

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def stop_all(processes, timeout_s: float = 10.0) -> None:
    """Stop every process still running: SIGINT to all at once, then SIGTERM and SIGKILL.

    SIGINT goes at once, as Ctrl-C in a launch would; SIGTERM and SIGKILL to any that is
    still there after timeout_s (testkit.stop_all).
    """
    testkit.stop_all([proc.process for proc in processes if proc.alive], timeout_s)
