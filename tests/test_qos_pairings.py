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

"""Check the QoS table of README.md pair by pair, over real rclpy.

Whatever QoS a user's node brings (rclpy's default, reliable/volatile/depth 10, as rviz2
and most code; or best effort, as sensor-data code), it matches the project's nodes, both
ways.

One graph (plant, estimator and controller nodes in this process, on a private Context)
serves every pairing: each user peer gets its own node, so a pairing that does not match
shows up as that peer receiving nothing (or the node never answering it).
"""

from types import SimpleNamespace

import pytest
from rclpy.parameter import Parameter
from rclpy.qos import (DurabilityPolicy, QoSProfile, ReliabilityPolicy,
                       qos_profile_sensor_data)

import testkit
from actuator_ros_utils import topics

pytestmark = pytest.mark.node

DEFAULT = QoSProfile(depth=10)                   # reliable, volatile: rclpy's default
BEST_EFFORT = qos_profile_sensor_data            # best effort, volatile, depth 5
USER_QOS = {'default': DEFAULT, 'best_effort': BEST_EFFORT}


@pytest.fixture(scope='module')
def graph():
    """Plant + estimator + controller nodes, and a factory of user peers, in one Context."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from angle_estimator.estimator_node import EstimatorNode
    from operator_controller.controller_node import ControllerNode
    from plant_sim.plant_node import PlantNode

    context = rclpy.Context()
    rclpy.init(context=context)
    executor = SingleThreadedExecutor(context=context)
    # The plant's commands come only from the user peers below: no controller drives it.
    plant = PlantNode(context=context, namespace='plant_side',
                      parameter_overrides=[Parameter('camera_rate_hz', value=20.0)])
    estimator = EstimatorNode(context=context, namespace='est_side')
    controller = ControllerNode(context=context, namespace='ctrl_side', parameter_overrides=[
        Parameter('watchdog_timeout_s', value=5.0)])
    nodes = [plant, estimator, controller]
    for node in nodes:
        executor.add_node(node)

    def spin_until(condition, timeout_s=10.0):
        return testkit.spin_until(executor, condition, timeout_s)

    def add(node):
        nodes.append(node)
        executor.add_node(node)
        return node

    def peer(namespace):
        return add(rclpy.create_node(f'user_{len(nodes)}', namespace=namespace,
                                     context=context))

    try:
        yield SimpleNamespace(spin_until=spin_until, peer=peer, add=add, context=context,
                              controller=controller)
    finally:
        executor.shutdown()
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown(context=context)


def _frames_from_plant(peer):
    """Return an Image a user can publish to the estimator: a real render of 1.0 rad."""
    from sensor_msgs.msg import Image

    from actuator_model import TABLE1
    from plant_sim.camera import CameraParameters, CameraRenderer
    image = CameraRenderer(CameraParameters(), TABLE1.length_m).render(1.0).image
    msg = Image(height=image.shape[0], width=image.shape[1], encoding='rgb8',
                step=image.shape[1] * 3, data=image.tobytes())
    msg.header.stamp = peer.get_clock().now().to_msg()
    return msg


@pytest.mark.parametrize('user', sorted(USER_QOS))
def test_camera_frames_reach_a_user_subscriber(graph, user):
    from sensor_msgs.msg import Image
    spin_until, peer = graph.spin_until, graph.peer
    node, frames = peer('plant_side'), []
    node.create_subscription(Image, topics.IMAGE, frames.append, USER_QOS[user])
    assert spin_until(lambda: len(frames) >= 2), f'{user} subscriber got no frame from the plant'
    assert frames[-1].width == 640 and frames[-1].encoding == 'rgb8'


@pytest.mark.parametrize('user', sorted(USER_QOS))
def test_frames_from_a_user_publisher_drive_the_estimator(graph, user):
    from sensor_msgs.msg import Image
    from std_msgs.msg import Float64
    spin_until, peer = graph.spin_until, graph.peer
    node, angles = peer('est_side'), []
    node.create_subscription(Float64, topics.ANGLE, lambda m: angles.append(m.data), DEFAULT)
    pub = node.create_publisher(Image, topics.IMAGE, USER_QOS[user])
    assert spin_until(lambda: pub.get_subscription_count() >= 1)

    def measured():
        pub.publish(_frames_from_plant(node))
        return spin_until(lambda: angles, 0.2)

    assert spin_until(measured, 10.0), f'{user} image publisher did not reach the estimator'
    assert angles[-1] == pytest.approx(1.0, abs=0.02)


@pytest.mark.parametrize('user', sorted(USER_QOS))
def test_angles_from_a_user_publisher_drive_the_controller_and_commands_reach_users(graph, user):
    from std_msgs.msg import Float64
    spin_until, peer = graph.spin_until, graph.peer
    node, commands = peer('ctrl_side'), []
    node.create_subscription(Float64, topics.PRESSURE_CMD, lambda m: commands.append(m.data),
                             USER_QOS[user])
    pub = node.create_publisher(Float64, topics.ANGLE, USER_QOS[user])
    assert spin_until(lambda: pub.get_subscription_count() >= 1)

    def answered():
        pub.publish(Float64(data=0.2))
        return spin_until(lambda: commands, 0.2)

    assert spin_until(answered, 10.0), f'{user} angle publisher/command subscriber unmatched'
    assert 0.0 <= commands[-1] <= 60e3


@pytest.mark.parametrize('user', sorted(USER_QOS))
def test_commands_from_a_user_publisher_reach_the_plant(graph, user):
    from std_msgs.msg import Float64
    spin_until, peer = graph.spin_until, graph.peer
    node, pressures = peer('plant_side'), []
    node.create_subscription(Float64, topics.PRESSURE_TRUE, lambda m: pressures.append(m.data),
                             DEFAULT)
    pub = node.create_publisher(Float64, topics.PRESSURE_CMD, USER_QOS[user])
    assert spin_until(lambda: pub.get_subscription_count() >= 1)

    def pressurised():
        pub.publish(Float64(data=5000.0))     # re-sent: the plant's command timeout is 0.5 s
        return spin_until(lambda: pressures and pressures[-1] > 4000.0, 0.1)

    assert spin_until(pressurised, 15.0), f'{user} command publisher did not reach the plant'
    pub.publish(Float64(data=0.0))


def test_a_default_ros2_topic_pub_and_a_latched_publisher_both_set_the_reference(graph):
    from std_msgs.msg import Float64

    from operator_controller.controller_node import ControllerNode
    spin_until, peer = graph.spin_until, graph.peer
    node = peer('ctrl_side')
    # `ros2 topic pub` on Jazzy: the 'default' profile (reliable, volatile, depth 10).
    volatile = node.create_publisher(Float64, topics.ANGLE_REF, DEFAULT)
    assert spin_until(lambda: volatile.get_subscription_count() >= 1)
    volatile.publish(Float64(data=1.25))
    assert spin_until(lambda: graph.controller.reference_rad == pytest.approx(1.25), 10.0)
    # A transient-local publisher (the experiment runner's) that published before any
    # subscriber existed: a controller started (or restarted) later still gets the value.
    latched = peer('late_side').create_publisher(Float64, topics.ANGLE_REF, QoSProfile(
        depth=1, reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL))
    latched.publish(Float64(data=2.5))
    late = graph.add(ControllerNode(context=graph.context, namespace='late_side'))
    assert spin_until(lambda: late.reference_rad == pytest.approx(2.5), 10.0)


@pytest.mark.parametrize('topic, type_name', [(topics.JOINT_STATES, 'JointState'),
                                              (topics.DIAGNOSTICS, 'DiagnosticArray')])
def test_standard_interfaces_reach_a_default_subscriber(graph, topic, type_name):
    from diagnostic_msgs.msg import DiagnosticArray
    from sensor_msgs.msg import JointState
    spin_until, peer = graph.spin_until, graph.peer
    node, got = peer('est_side'), []
    node.create_subscription({'JointState': JointState, 'DiagnosticArray': DiagnosticArray}
                             [type_name], topic, got.append, DEFAULT)
    if topic == topics.JOINT_STATES:
        from sensor_msgs.msg import Image
        pub = node.create_publisher(Image, topics.IMAGE, DEFAULT)
        assert spin_until(lambda: pub.get_subscription_count() >= 1)

        def published():
            pub.publish(_frames_from_plant(node))
            return spin_until(lambda: got, 0.2)
        assert spin_until(published, 10.0)
        assert got[-1].name == ['bending_joint']
        assert got[-1].position[0] == pytest.approx(1.0, abs=0.02)
    else:
        assert spin_until(lambda: got, 15.0)
