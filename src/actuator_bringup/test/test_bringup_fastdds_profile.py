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

"""The shipped Fast DDS profile lets a stopping node's linger see its acknowledgements.

A node's stop waits (stop_signals.linger, at most STOP_ACK_S) until every reliable reader has
acknowledged what it published, so that the controller's 0 Pa reaches them. A reader
acknowledges a writer's heartbeat; with Fast DDS's default period (3 s) about half the waits
ran out (docs/safety.md, "The linger's acknowledgement"). The profile's 50 ms heartbeat
brings each acknowledgement well within the budget.
"""

import os
import sys
import xml.etree.ElementTree as ElementTree

import pytest

from actuator_ros_utils.stop_signals import STOP_ACK_S
import testkit

PUBLISHES = 10
NS = '{http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles}'
READER = ('import rclpy\n'
          'from rclpy.qos import QoSProfile, ReliabilityPolicy\n'
          'from std_msgs.msg import Float64\n'
          'rclpy.init()\n'
          'node = rclpy.create_node("ack_reader")\n'
          'node.create_subscription(Float64, "ack_probe", lambda msg: None,\n'
          '    QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))\n'
          'rclpy.spin(node)\n')


def test_the_default_writer_profile_sets_a_short_heartbeat():
    root = ElementTree.parse(testkit.FASTDDS_PROFILE).getroot()
    writers = [w for w in root.iter(f'{NS}data_writer') if w.get('is_default_profile') == 'true']
    assert len(writers) == 1
    period = writers[0].find(f'{NS}times/{NS}heartbeatPeriod')
    period_s = int(period.find(f'{NS}sec').text) + int(period.find(f'{NS}nanosec').text) * 1e-9
    assert 0.0 < period_s <= STOP_ACK_S / 10, period_s


@pytest.mark.process
def test_every_publish_is_acknowledged_within_the_linger_budget(ros_context, processes):
    """A reliable reader in another process acknowledges each of 10 publishes in STOP_ACK_S."""
    from rclpy.duration import Duration
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Float64
    import rclpy

    assert os.environ.get('FASTRTPS_DEFAULT_PROFILES_FILE') == str(testkit.FASTDDS_PROFILE)
    context, executor, spin_until = ros_context
    node = rclpy.create_node('ack_writer', context=context)
    executor.add_node(node)
    publisher = node.create_publisher(Float64, 'ack_probe', QoSProfile(
        depth=10, reliability=ReliabilityPolicy.RELIABLE))
    reader = processes.start('ack_reader', [sys.executable, '-c', READER])
    assert spin_until(lambda: publisher.get_subscription_count() == 1 or not reader.running(),
                      30.0) and reader.running(), processes.output()
    # Matched both ways: the reader has taken one sample and acknowledged it (a condition).
    publisher.publish(Float64(data=-1.0))
    assert publisher.wait_for_all_acked(Duration(seconds=30.0)), processes.output()
    acked = []
    for i in range(PUBLISHES):
        publisher.publish(Float64(data=float(i)))
        acked.append(publisher.wait_for_all_acked(Duration(seconds=STOP_ACK_S)))
    assert all(acked), acked
