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

"""/diagnostics from every node, as diagnostic_updater publishes it (about 1 Hz).

`status_message` is pure (no rclpy): it turns what a node reports, a level
name, a one-line message and {key: value}, into a diagnostic_msgs
DiagnosticStatus. `DiagnosticsPublisher` glues it to a node: a timer calls
the node's `fill()` and publishes a DiagnosticArray on /diagnostics. The
status name is the node's fully qualified name and the task name
("/arm1/controller: control loop"), so two actuators in one graph stay apart
in rqt_robot_monitor or Foxglove.
"""

import math

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from .qos import DIAGNOSTICS_QOS
from .topics import DIAGNOSTICS

LEVELS = {'OK': DiagnosticStatus.OK, 'WARN': DiagnosticStatus.WARN,
          'ERROR': DiagnosticStatus.ERROR, 'STALE': DiagnosticStatus.STALE}


def _text(value) -> str:
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, float):
        return f'{value:.6g}' if math.isfinite(value) else str(value)
    return str(value)


def status_message(name: str, hardware_id: str, level: str, message: str,
                   values: dict) -> DiagnosticStatus:
    """DiagnosticStatus for one task; ValueError for an unknown level name."""
    if level not in LEVELS:
        raise ValueError(f'diagnostic level must be one of {", ".join(LEVELS)}, got {level!r}')
    return DiagnosticStatus(
        level=LEVELS[level], name=name, message=str(message), hardware_id=hardware_id,
        values=[KeyValue(key=str(key), value=_text(value)) for key, value in values.items()])


class DiagnosticsPublisher:
    """Publishes `fill()` -> (level, message, {key: value}) every period_s on /diagnostics.

    A `fill` that raises is reported as an ERROR status with the exception,
    never taken out on the node. `hardware_id` names what the status is
    about (diagnostic_aggregator and rqt_robot_monitor group by it); it must
    not be empty.
    """

    def __init__(self, node, task: str, fill, hardware_id: str, period_s: float = 1.0):
        if not str(hardware_id).strip():
            raise ValueError('hardware_id must name what the status is about, got '
                             f'{hardware_id!r}')
        self._node = node
        self._fill = fill
        self.name = f'{node.get_fully_qualified_name()}: {task}'
        self.hardware_id = str(hardware_id)
        self._pub = node.create_publisher(DiagnosticArray, DIAGNOSTICS, DIAGNOSTICS_QOS)
        self._timer = node.create_timer(period_s, self.publish)

    def status(self) -> DiagnosticStatus:
        try:
            level, message, values = self._fill()
            return status_message(self.name, self.hardware_id, level, message, values)
        except Exception as exc:  # noqa: BLE001 - diagnostics must never take the node down
            return status_message(self.name, self.hardware_id, 'ERROR',
                                  f'diagnostics failed: {type(exc).__name__}: {exc}', {})

    def publish(self) -> None:
        msg = DiagnosticArray(status=[self.status()])
        msg.header.stamp = self._node.get_clock().now().to_msg()
        self._pub.publish(msg)

    def destroy(self) -> None:
        self._node.destroy_timer(self._timer)
        self._node.destroy_publisher(self._pub)
