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

"""GripEstimatorNode over real rclpy: free -> no contact, pressing -> contact and force."""

import math

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.parameter import Parameter
from std_msgs.msg import Bool, Float64

from actuator_model.grip import free_effective_pressure_pa, pressure_for_tip_force_pa
from operator_controller.grip_estimator import SPECS, GripEstimatorParameters
from operator_controller.grip_estimator_node import GripEstimatorNode

pytestmark = pytest.mark.node
NOMINAL = GripEstimatorParameters().actuator


def test_grip_estimator_node_detects_contact_and_estimates_the_force(ros_context):
    import rclpy
    context, executor, spin_until = ros_context
    # The samples come as fast as the executor spins (ms apart, not 0.1 s): no lag alignment
    # and no timing term, or the estimator would weigh them as a very fast motion.
    node = GripEstimatorNode(context=context, parameter_overrides=[
        Parameter('lag_s', value=0.0), Parameter('timing_uncertainty_s', value=0.0)])
    executor.add_node(node)
    probe = rclpy.create_node('grip_estimator_probe', context=context)
    executor.add_node(probe)
    forces, contacts, diagnostics = [], [], []
    probe.create_subscription(Float64, 'actuator/grip_force', lambda m: forces.append(m.data), 10)
    probe.create_subscription(Bool, 'actuator/contact', lambda m: contacts.append(m.data), 10)
    probe.create_subscription(DiagnosticArray, '/diagnostics', diagnostics.append, 10)
    angle_pub = probe.create_publisher(Float64, 'actuator/angle', 10)
    pressure_pub = probe.create_publisher(Float64, 'plant/pressure', 10)
    assert spin_until(lambda: angle_pub.get_subscription_count() and
                      pressure_pub.get_subscription_count(), 10.0)

    def sample(angle, pressure):
        count = min(len(forces), len(contacts))
        pressure_pub.publish(Float64(data=pressure))
        # the pressure first (best effort, same process: it arrives), then the angle
        assert spin_until(lambda: node._pressure == pressure, 5.0)
        angle_pub.publish(Float64(data=angle))
        assert spin_until(lambda: min(len(forces), len(contacts)) > count, 5.0)

    # free approach on the nominal curve: calibrates, no contact, no force
    for k in range(1, 16):
        theta = 0.1 * k
        sample(theta, NOMINAL.dead_zone_pa + free_effective_pressure_pa(theta, NOMINAL))
    assert not any(contacts) and max(forces) < 1e-5
    assert node.estimator.armed
    # blocked at 1.5 rad, pressing with 0.3 mN
    for _ in range(5):
        sample(1.5, pressure_for_tip_force_pa(3e-4, 1.5, NOMINAL))
    assert contacts[-1] is True
    assert forces[-1] == pytest.approx(3e-4, rel=0.05)
    # bad input: a NaN angle is refused, the node goes on
    angle_pub.publish(Float64(data=math.nan))
    assert spin_until(lambda: node.rejected >= 1, 5.0)
    sample(1.5, NOMINAL.dead_zone_pa + free_effective_pressure_pa(1.5, NOMINAL))
    assert contacts[-1] is False   # released: the force went below the off threshold
    assert spin_until(lambda: any(s.name.endswith('grip force estimate') and any(
        kv.key == 'contact_switches' and kv.value == '2' for kv in s.values)
        for d in diagnostics for s in d.status), 5.0)


def test_grip_estimator_node_parameters(ros_context):
    context, executor, _ = ros_context
    node = GripEstimatorNode(context=context, parameter_overrides=[
        Parameter('contact_on_n', value=1e-4)])
    executor.add_node(node)
    assert node.estimator.params.contact_on_n == 1e-4
    bad = node.set_parameters([Parameter('contact_off_n', value=2e-4)])[0]
    assert not bad.successful and 'contact_on_n' in bad.reason
    assert not node.set_parameters([Parameter('lag_s', value=-1.0)])[0].successful
    good = node.set_parameters([Parameter('dead_zone_pa', value=2500.0)])[0]
    assert good.successful and node.estimator.params.actuator.dead_zone_pa == 2500.0
    described = node.describe_parameters([s.name for s in SPECS])
    assert all(d.description for d in described)


def test_grip_estimator_node_refuses_a_bad_override(ros_context):
    context, _, _ = ros_context
    with pytest.raises(ValueError, match='pressure_topic'):
        GripEstimatorNode(context=context, parameter_overrides=[
            Parameter('pressure_topic', value='nowhere')])
