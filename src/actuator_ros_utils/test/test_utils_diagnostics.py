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

"""/diagnostics: status built from what a node reports, published about once a second."""

import pytest
from diagnostic_msgs.msg import DiagnosticStatus

from actuator_ros_utils.diagnostics import status_message


def test_status_message_levels_and_values():
    status = status_message('/arm1/plant: simulation', 'sim', 'WARN', 'lagging',
                            {'rate_hz': 9.987654321, 'ok': True, 'count': 3, 'nan': float('nan')})
    assert status.level == DiagnosticStatus.WARN and status.name == '/arm1/plant: simulation'
    assert {kv.key: kv.value for kv in status.values} == {
        'rate_hz': '9.98765', 'ok': 'true', 'count': '3', 'nan': 'nan'}
    with pytest.raises(ValueError, match='one of OK, WARN, ERROR, STALE'):
        status_message('x', '', 'BAD', '', {})


@pytest.mark.node
def test_publisher_sends_the_nodes_report_and_survives_a_failing_fill(ros_context):
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray

    from actuator_ros_utils.diagnostics import DiagnosticsPublisher
    context, executor, spin_until = ros_context
    node = rclpy.create_node('diag_test', namespace='arm1', context=context)
    peer = rclpy.create_node('diag_peer', context=context)
    executor.add_node(node)
    executor.add_node(peer)
    received = []
    peer.create_subscription(DiagnosticArray, '/diagnostics', received.append, 10)
    reports = iter([('OK', 'fine', {'frames': 1})])

    def fill():
        return next(reports)   # the second call raises StopIteration

    DiagnosticsPublisher(node, 'camera', fill, period_s=0.05, hardware_id='cam0')
    assert spin_until(lambda: len(received) >= 2, 10.0)
    first, second = received[0].status[0], received[1].status[0]
    assert first.name == '/arm1/diag_test: camera' and first.hardware_id == 'cam0'
    assert first.level == DiagnosticStatus.OK and first.values[0].value == '1'
    assert second.level == DiagnosticStatus.ERROR and 'StopIteration' in second.message
