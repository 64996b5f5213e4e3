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

"""QoS profiles of the project, chosen in one place and passed to every node.

REP 2003 (sensor data and map QoS settings) for sensor drivers: publishers
offer RELIABLE + VOLATILE, subscribers request BEST_EFFORT. A reliable
publisher matches both a best-effort and a reliable subscriber, and a
best-effort subscriber matches both kinds of publisher, so whatever QoS a
user's node brings (rviz2, `ros2 topic pub`/`echo` with defaults, Foxglove)
it matches ours. README.md lists topic by topic what is offered and asked.

The reference is the exception that needs history: the experiment runner
(and anyone who wants it) publishes it TRANSIENT_LOCAL, so that a controller
started or restarted after the reference was sent still gets it. A
TRANSIENT_LOCAL subscription does not match a VOLATILE publisher (such as
a default `ros2 topic pub`), so a reference consumer subscribes twice: with
REFERENCE_SUB_QOS (matches every publisher) and REFERENCE_LATCHED_SUB_QOS
(receives the latched sample of a transient-local publisher).
"""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy


def _profile(reliability, depth, durability=DurabilityPolicy.VOLATILE) -> QoSProfile:
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=reliability,
                      durability=durability)


_RELIABLE, _BEST_EFFORT = ReliabilityPolicy.RELIABLE, ReliabilityPolicy.BEST_EFFORT

#: camera/image_raw (and /compressed) publishers: a small queue, a slow reader
#: never makes the camera hold more than two frames.
IMAGE_PUB_QOS = _profile(_RELIABLE, 2)
#: camera/image_raw subscribers: the newest frame only.
IMAGE_SUB_QOS = _profile(_BEST_EFFORT, 1)
#: Float64 state and command publishers (actuator/angle, actuator/pressure_cmd,
#: plant/*, actuator/pressure_out, ...) and joint_states.
STATE_PUB_QOS = _profile(_RELIABLE, 10)
#: Float64 state and command subscribers.
STATE_SUB_QOS = _profile(_BEST_EFFORT, 10)
#: actuator/angle_ref publishers: the current reference stays available.
REFERENCE_PUB_QOS = _profile(_RELIABLE, 1, DurabilityPolicy.TRANSIENT_LOCAL)
#: actuator/angle_ref subscription that matches any publisher.
REFERENCE_SUB_QOS = _profile(_BEST_EFFORT, 10)
#: actuator/angle_ref subscription that receives a transient-local publisher's last sample.
REFERENCE_LATCHED_SUB_QOS = _profile(_RELIABLE, 1, DurabilityPolicy.TRANSIENT_LOCAL)
#: /diagnostics publishers (diagnostic_updater's default: reliable, depth 10).
DIAGNOSTICS_QOS = _profile(_RELIABLE, 10)
#: /clock publishers: reliable is compatible with rclpy's best-effort /clock subscription.
CLOCK_PUB_QOS = _profile(_RELIABLE, 1)
