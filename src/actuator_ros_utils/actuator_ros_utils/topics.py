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

"""Topic names of the project (relative, so namespaces and remaps apply), in one place.

SI units on every Float64 topic (REP 103). The QoS each topic is published
and subscribed with lives beside them in `qos.py`; README.md has the table.
"""

#: sensor_msgs/Image from the camera (simulated or real).
IMAGE = 'camera/image_raw'
#: sensor_msgs/CompressedImage, image_transport's naming for the compressed plugin.
IMAGE_COMPRESSED = IMAGE + '/compressed'
#: std_msgs/Float64 [rad], bending angle estimated from the images.
ANGLE = 'actuator/angle'
#: std_msgs/Float64 [Pa], pressure commanded by the controller, in [0, 60 kPa].
PRESSURE_CMD = 'actuator/pressure_cmd'
#: std_msgs/Float64 [rad], angle reference.
ANGLE_REF = 'actuator/angle_ref'
#: std_msgs/Float64 [rad], simulator ground truth.
ANGLE_TRUE = 'plant/angle_true'
#: std_msgs/Float64 [Pa], simulator ground truth (chamber pressure).
PRESSURE_TRUE = 'plant/pressure'
#: std_msgs/Float64 [Pa], what a regulator driver sent to the hardware.
PRESSURE_OUT = 'actuator/pressure_out'
#: std_msgs/Float64 [Pa], pressure read back by a regulator driver's sensor.
PRESSURE_MEASURED = 'actuator/pressure_measured'
#: std_msgs/Float64 [N], simulator ground truth: the object's contact force on the body.
GRIP_FORCE_TRUE = 'plant/grip_force_true'
#: std_msgs/Float64 [N], grip force estimated from pressure and angle (docs/grip.md).
GRIP_FORCE = 'actuator/grip_force'
#: std_msgs/Bool, whether the grip force estimator sees a contact.
CONTACT = 'actuator/contact'
#: std_msgs/Float64 [N], grip force reference of the grasp controller.
GRIP_FORCE_REF = 'actuator/grip_force_ref'
#: std_msgs/Bool, true: grasp (approach, grip), false: release.
GRASP = 'actuator/grasp'
#: sensor_msgs/JointState, the bending angle as a joint (robot_state_publisher, rviz2).
JOINT_STATES = 'joint_states'
#: diagnostic_msgs/DiagnosticArray, absolute as in every ROS 2 stack.
DIAGNOSTICS = '/diagnostics'
#: rosgraph_msgs/Clock, absolute: what nodes with use_sim_time follow.
CLOCK = '/clock'

#: The six topics of the contract (README), recorded by every experiment.
CONTRACT_TOPICS = (IMAGE, ANGLE, PRESSURE_CMD, ANGLE_REF, ANGLE_TRUE, PRESSURE_TRUE)
