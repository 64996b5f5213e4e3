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
and is given the message type, QoS and what to send or check.
"""

import time


def publish_paced(node_name, topic, msg_type, qos, count, rate_hz, wait_s, message_for) -> int:
    """Publish `count` messages at rate_hz once a subscriber is there; how many were sent.

    message_for(i, stamp) returns the i-th message with header.stamp = stamp,
    the time taken before it is built (coding time counts). SIGINT ends the
    sending early. The node lingers 1 s after the last message so that it
    reaches the subscriber before the participant goes.
    """
    import rclpy
    rclpy.init()
    node = rclpy.create_node(node_name)
    pub = node.create_publisher(msg_type, topic, qos)
    deadline = time.monotonic() + wait_s
    while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
        time.sleep(0.02)
    time.sleep(0.5)                      # let the subscriber's reader match completely
    start = time.monotonic()
    sent = 0
    try:
        for i in range(count):
            delay = start + i / rate_hz - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            pub.publish(message_for(i, node.get_clock().now().to_msg()))
            sent += 1
    except KeyboardInterrupt:
        pass
    time.sleep(1.0)
    node.destroy_node()
    rclpy.try_shutdown()
    return sent


def receive_latencies(node_name, topic, msg_type, qos, count, timeout_s, ready=None) -> list:
    """Latencies [ms] (arrival - header stamp) of up to `count` messages within timeout_s.

    ready(msg), when given, runs before the arrival time is taken (e.g. the
    decoding of a compressed frame); a message it returns False for is not
    counted.
    """
    import rclpy
    rclpy.init()
    node = rclpy.create_node(node_name)
    latencies = []

    def on_message(msg):
        if ready is not None and not ready(msg):
            return
        now = node.get_clock().now().nanoseconds
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        latencies.append((now - stamp) * 1e-6)
    node.create_subscription(msg_type, topic, on_message, qos)
    deadline = time.monotonic() + timeout_s
    while len(latencies) < count and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    node.destroy_node()
    rclpy.try_shutdown()
    return latencies
