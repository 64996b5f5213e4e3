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

"""Helper processes of the cross-host test, each started on a simulated host.

python netns_roles.py witness OUT.json TOPIC...
Subscribes (reliable, keep-all, serialized) to the topics published on its
own host and, on SIGINT/SIGTERM, writes every message it received as
[receive time ns, first 24 bytes hex] per topic: what the publishers sent.
Prints 'witness: receiving' once every topic has delivered a message.
python netns_roles.py driver OUT.json REFERENCE_RAD DURATION_S TOPIC...
The experiment runner's node (actuator_bringup.runner_node.RunnerNode): waits
until estimates and commands arrive, every reference subscription (the
controller's, the recorder's) is matched and the recorder has subscribed to
every TOPIC, as the runner does; then holds 0.5 s, publishes the reference
every 0.5 s for DURATION_S and writes how often it did.
"""

import json
import os
import signal
import sys
import time

#: Bytes of each serialized message kept: CDR header + the image stamp (unique per
#: frame) or the whole Float64.
KEY_BYTES = 24
READY_TIMEOUT_S = 30.0


def message_key(data: bytes) -> str:
    return bytes(data[:KEY_BYTES]).hex()


def _message_class(topic: str):
    from actuator_ros_utils import topics
    if topic == topics.IMAGE:
        from sensor_msgs.msg import Image
        return Image
    if topic == topics.IMAGE_COMPRESSED:
        from sensor_msgs.msg import CompressedImage
        return CompressedImage
    from std_msgs.msg import Float64
    return Float64


def witness(out_path: str, topic_names) -> int:
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    from rclpy.signals import SignalHandlerOptions
    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda signum, _frame: stop.append(signum))
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node('cross_host_witness')
    qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.VOLATILE)
    seen = {name: [] for name in topic_names}
    for name in topic_names:
        node.create_subscription(
            _message_class(name), name,
            lambda data, got=seen[name]: got.append(
                [node.get_clock().now().nanoseconds, message_key(data)]),
            qos, raw=True)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    receiving, report_at = False, time.monotonic() + 5.0
    while not stop:
        executor.spin_once(timeout_sec=0.05)
        if not receiving and all(seen.values()):
            receiving = True
            print('witness: receiving', flush=True)
        elif not receiving and time.monotonic() > report_at:
            report_at += 5.0
            print(f'witness: nothing yet on {[t for t, got in seen.items() if not got]}',
                  flush=True)
    with open(out_path, 'w', encoding='utf-8') as stream:
        json.dump({node.resolve_topic_name(t): got for t, got in seen.items()}, stream)
    executor.shutdown()
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


def driver(out_path: str, reference_rad: float, duration_s: float, topic_names) -> int:
    from actuator_bringup.experiment import PRE_STEP_S, REFERENCE_REPEAT_S
    from actuator_bringup.runner_node import RunnerNode
    drv = RunnerNode(dict(os.environ))
    result = {'published': 0}
    try:
        start = time.monotonic()
        while not (drv.angles > 0 and drv.commands > 0 and drv.reference_matched()
                   and all(drv.recorder_has(t) for t in topic_names)):
            if time.monotonic() - start > READY_TIMEOUT_S:
                missing = [t for t in topic_names if not drv.recorder_has(t)]
                print(f'driver: not ready after {READY_TIMEOUT_S:g} s: estimates '
                      f'{drv.angles}, commands {drv.commands}, reference matched '
                      f'{drv.reference_matched()}, recorder lacks {missing}',
                      file=sys.stderr, flush=True)
                return 1
            drv.spin_for(0.1)
        result['ready_after_s'] = time.monotonic() - start
        print('driver: ready', flush=True)
        drv.spin_for(PRE_STEP_S)
        end = time.monotonic() + duration_s
        while time.monotonic() < end:
            drv.publish_reference(reference_rad)
            result['published'] += 1
            drv.spin_for(min(REFERENCE_REPEAT_S, max(0.0, end - time.monotonic())))
        drv.spin_for(0.3)      # let the last reference reach its readers
    finally:
        drv.close()
        with open(out_path, 'w', encoding='utf-8') as stream:
            json.dump(result, stream)
    print('driver: done', flush=True)
    return 0


def main(argv) -> int:
    if len(argv) >= 2 and argv[0] == 'witness':
        return witness(argv[1], argv[2:])
    if len(argv) >= 4 and argv[0] == 'driver':
        return driver(argv[1], float(argv[2]), float(argv[3]), argv[4:])
    print(__doc__, file=sys.stderr)
    return 2


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
