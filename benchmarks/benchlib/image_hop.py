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

"""The two ends of an image hop between processes: a paced publisher, a timing subscriber.

Each runs in a child process of its own (rclpy.init with the default context)
and is given the message type, QoS and what to send or check. They shake hands on two
side topics, `<topic>/ready` and `<topic>/done` (std_msgs/Empty, reliable, transient
local): the publisher starts once the subscriber's reader has matched its writer (a
volatile reader that matches late misses what came before: seen under load, 2 of 20
frames), and goes once the subscriber is done (what it sent has arrived or never will).
"""

import time


def _handshake_qos():
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    return QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


def _spin_until(node, condition, timeout_s) -> bool:
    import rclpy
    deadline = time.monotonic() + timeout_s
    while not condition() and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.02)
    return bool(condition())


def publish_paced(node_name, topic, msg_type, qos, count, rate_hz, wait_s, message_for) -> int:
    """Publish `count` messages at rate_hz once a subscriber is ready; how many were sent.

    message_for(i, stamp) returns the i-th message with header.stamp = stamp,
    the time taken before it is built (coding time counts). SIGINT ends the
    sending early. Ready: the subscriber's `<topic>/ready`, sent once its reader matched
    this writer (at most wait_s); after the last message the node stays until its
    `<topic>/done` (at most wait_s), so that everything reaches it before the participant
    goes.
    """
    import rclpy
    from std_msgs.msg import Empty
    rclpy.init()
    node = rclpy.create_node(node_name)
    pub = node.create_publisher(msg_type, topic, qos)
    flags = {'ready': False, 'done': False}
    for flag in flags:
        node.create_subscription(Empty, f'{topic}/{flag}',
                                 lambda _m, flag=flag: flags.__setitem__(flag, True),
                                 _handshake_qos())
    _spin_until(node, lambda: flags['ready'] and pub.get_subscription_count() > 0, wait_s)
    start = time.monotonic()
    sent = 0
    try:
        for i in range(count):
            delay = start + i / rate_hz - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            pub.publish(message_for(i, node.get_clock().now().to_msg()))
            sent += 1
        _spin_until(node, lambda: flags['done'], wait_s)
    except KeyboardInterrupt:
        pass
    node.destroy_node()
    rclpy.try_shutdown()
    return sent


def receive_latencies(node_name, topic, msg_type, qos, count, timeout_s, ready=None) -> list:
    """Latencies [ms] (arrival - header stamp) of up to `count` messages within timeout_s.

    ready(msg), when given, runs before the arrival time is taken (e.g. the
    decoding of a compressed frame); a message it returns False for is not
    counted. Says `<topic>/ready` once its reader matched a writer, `<topic>/done` at
    the end.
    """
    import rclpy
    from std_msgs.msg import Empty
    rclpy.init()
    node = rclpy.create_node(node_name)
    latencies = []

    def on_message(msg):
        if ready is not None and not ready(msg):
            return
        now = node.get_clock().now().nanoseconds
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        latencies.append((now - stamp) * 1e-6)
    sub = node.create_subscription(msg_type, topic, on_message, qos)
    said = {flag: node.create_publisher(Empty, f'{topic}/{flag}', _handshake_qos())
            for flag in ('ready', 'done')}
    deadline = time.monotonic() + timeout_s
    _spin_until(node, lambda: sub.get_publisher_count() > 0, timeout_s)
    said['ready'].publish(Empty())
    while len(latencies) < count and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    said['done'].publish(Empty())
    from rclpy.duration import Duration
    said['done'].wait_for_all_acked(Duration(seconds=5.0))
    node.destroy_node()
    rclpy.try_shutdown()
    return latencies
