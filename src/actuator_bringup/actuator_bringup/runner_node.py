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

"""The experiment runner's own node: publishes the reference, watches readiness and cross-talk.

It lives in the experiment's namespace (relative topic names from
actuator_ros_utils.topics) and its own rclpy Context, so that the runner can
start one after the other in one process. The reference goes out with
REFERENCE_PUB_QOS (reliable, transient local): a controller or recorder that
matches late still gets the current value.

Readiness is judged on what this node can observe, not on timing:
- the estimator's angles arrive here (so frames reach the estimator),
- the controller's commands arrive here (so angles reach the controller: it
  publishes one command per angle), and on a bench what the regulator sent
  (so commands reach the regulator): the graph's `received` topics,
- every subscription that the graph shows on the reference topic, among
  them the controller's and the recorder's, is matched by this node's
  publisher (`get_subscription_count`, counted at the publisher), however
  many subscriptions each of them holds (the controller holds two: best
  effort and transient local),
- the recorder has subscribed to every topic it records,
- on a bench, the hardware drivers (camera, regulator) have reported on
  /diagnostics and neither reports ERROR (a camera that cannot open its
  device, a regulator whose serial port fails: the run would record
  nothing or hold 0 Pa); an ERROR during the run stops it;
- in simulation, the plant reports on /diagnostics that commands reached
  it (its `commands` count): the runner receiving the controller's commands
  does not mean the plant does: its subscription can match seconds later,
  and the first step would then start from 0 Pa (docs/experiments.md).
"""

from __future__ import annotations

import os
import time

from actuator_bringup.at_rest import RestMonitor
from actuator_bringup.graphs import RUNNER_NODE, SIM_PUBLISHERS
from actuator_ros_utils import topics

NODE_NAME = RUNNER_NODE


def crosstalk(publishers: dict) -> list:
    """Topics with more than one publisher: {topic: [node names]} -> one line per topic."""
    return [f'{topic}: {len(nodes)} publishers ({", ".join(sorted(nodes))}), one expected'
            for topic, nodes in sorted(publishers.items()) if len(nodes) > 1]


def status_owner(status_name: str, namespace: str, watched) -> str | None:
    """Return the watched node a /diagnostics status belongs to, or None.

    DiagnosticsPublisher names a status `<fully qualified node name>: <task>`
    ('/rig/regulator: regulator'), so nodes of other namespaces never match.
    """
    prefix = '/' + namespace.strip('/') + '/' if namespace.strip('/') else '/'
    for node in watched:
        if status_name.startswith(f'{prefix}{node}: '):
            return node
    return None


def reports_loop_running(values: dict) -> bool:
    """Tell whether a controller's /diagnostics values say its loop runs.

    Commands applied (not frozen) and no first command held after a start.
    """
    return (values.get('commands_applied') == 'true'
            and values.get('first_command_held') == 'false')


#: DiagnosticStatus.ERROR (diagnostic_msgs): the level at which a driver has failed.
ERROR_LEVEL = 2


class RunnerNode:
    """Holds a private Context, one node in `namespace` and its executor.

    received: Float64 topics whose messages it counts (`received[topic]`);
    publishers: topic -> the one node expected to publish it (cross-talk);
    watched: nodes whose latest /diagnostics status it keeps
    (`statuses[node] = (level, message)`, `reported[node] = {key: value}`) and judges
    (`unreported()`, `faults()`);
    controlling: nodes that run the control loop, whose latest status it keeps too, for
    `loop_running()` only.
    """

    def __init__(self, env: dict, namespace: str = '',
                 received=(topics.ANGLE, topics.PRESSURE_CMD), publishers=None, watched=(),
                 controlling=()):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions
        from std_msgs.msg import Float64

        from actuator_ros_utils.qos import REFERENCE_PUB_QOS, STATE_SUB_QOS
        self._rclpy = rclpy
        self._Float64 = Float64
        # rcl reads the domain and the transport profile from the environment.
        os.environ.update({k: v for k, v in env.items()
                           if k.startswith(('ROS_', 'FASTRTPS_')) and k != 'ROS_LOG_DIR'})
        self.context = rclpy.Context()
        rclpy.init(context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node(NODE_NAME, namespace=namespace or '/',
                                      context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.ref_pub = self.node.create_publisher(Float64, topics.ANGLE_REF, REFERENCE_PUB_QOS)
        self.publishers_expected = dict(SIM_PUBLISHERS if publishers is None else publishers)
        self.received = {topic: 0 for topic in received}
        self.rest = RestMonitor()   # the commands received, while they are counted
        for topic in received:
            self.node.create_subscription(Float64, topic, self._counter(topic), STATE_SUB_QOS)
        self._namespace, self._watched = namespace, tuple(watched)
        self._kept = self._watched + tuple(n for n in controlling if n not in self._watched)
        self.statuses, self.reported = {}, {}
        if self._kept:
            from diagnostic_msgs.msg import DiagnosticArray

            from actuator_ros_utils.qos import DIAGNOSTICS_QOS
            self.node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS,
                                          self._on_diagnostics, DIAGNOSTICS_QOS)

    def _on_diagnostics(self, msg):
        for status in msg.status:
            owner = status_owner(status.name, self._namespace, self._kept)
            if owner is not None:
                level = status.level  # a `byte` field: bytes of length 1 in rclpy
                self.statuses[owner] = (level[0] if isinstance(level, bytes) else int(level),
                                        status.message)
                self.reported[owner] = {kv.key: kv.value for kv in status.values}

    def reported_number(self, node: str, key: str) -> float:
        """Return the number `key` of the node's latest /diagnostics status (NaN: not reported)."""
        try:
            return float(self.reported.get(node, {})[key])
        except (KeyError, ValueError):
            return float('nan')

    def unreported(self) -> list:
        """Watched nodes that have not reported on /diagnostics yet."""
        return [n for n in self._watched if n not in self.statuses]

    def faults(self) -> list:
        """'node: message' for every watched node whose latest status is ERROR (or worse)."""
        return [f'{node}: {message}' for node, (level, message) in sorted(self.statuses.items())
                if level >= ERROR_LEVEL and node in self._watched]

    def loop_running(self, node: str) -> bool:
        """Tell whether the controller `node` last reported its loop running.

        Its commands applied (not frozen) and its first command after a start no longer
        held (operator_controller's /diagnostics keys `commands_applied`,
        `first_command_held`).
        """
        return reports_loop_running(self.reported.get(node, {}))

    @property
    def angles(self) -> int:
        """Estimated angles received (when counted)."""
        return self.received.get(topics.ANGLE, 0)

    @property
    def commands(self) -> int:
        """Pressure commands received (when counted)."""
        return self.received.get(topics.PRESSURE_CMD, 0)

    def _counter(self, topic):
        def count(msg):
            self.received[topic] += 1
            if topic == topics.PRESSURE_CMD:
                self.rest.add(time.monotonic(), msg.data)
        return count

    def commands_at_rest(self) -> bool:
        """Tell whether the commands of the last at_rest.REST_WINDOW_S stood still."""
        return self.rest.at_rest(time.monotonic())

    def commands_span_pa(self) -> float:
        """How far the commands of the last at_rest.REST_WINDOW_S spread [Pa] (inf: unknown)."""
        return self.rest.span_pa(time.monotonic())

    def spin_for(self, seconds: float) -> None:
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=min(0.05, max(0.0, deadline - time.monotonic())))

    def resolve(self, topic: str) -> str:
        return self.node.resolve_topic_name(topic)

    def subscribers(self, topic: str) -> list:
        infos = self.node.get_subscriptions_info_by_topic(self.resolve(topic))
        return [i.node_name for i in infos]

    def publishers(self, topic: str) -> list:
        return [i.node_name for i in self.node.get_publishers_info_by_topic(self.resolve(topic))]

    def recorder_has(self, topic: str) -> bool:
        return 'recorder' in self.subscribers(topic)

    def reference_matched(self, nodes=('controller', 'recorder')) -> bool:
        """Every subscription on the reference, including those of `nodes`, is matched."""
        names = self.subscribers(topics.ANGLE_REF)
        return (all(n in names for n in nodes)
                and self.ref_pub.get_subscription_count() >= len(names))

    def crosstalk(self) -> list:
        """Lines naming every topic of this experiment that another node also publishes."""
        return crosstalk({self.resolve(t): self.publishers(t) for t in self.publishers_expected})

    def publish_reference(self, value: float) -> None:
        self.ref_pub.publish(self._Float64(data=float(value)))

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self._rclpy.try_shutdown(context=self.context)
