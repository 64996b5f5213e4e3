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

"""GraspNode over real rclpy: commands per angle sample, grasp switch, watchdog, parameters."""

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.parameter import Parameter
from std_msgs.msg import Bool, Float64

from actuator_model.grip import free_effective_pressure_pa
from operator_controller.grasp_node import GraspNode

pytestmark = pytest.mark.node


def test_grasp_node_commands_switches_and_falls_to_zero(ros_context):
    import rclpy
    context, executor, spin_until = ros_context
    node = GraspNode(context=context, parameter_overrides=[
        Parameter('watchdog_timeout_s', value=0.3), Parameter('max_pressure_pa', value=20e3)])
    executor.add_node(node)
    probe = rclpy.create_node('grasp_probe', context=context)
    executor.add_node(probe)
    commands, diagnostics = [], []
    probe.create_subscription(Float64, 'actuator/pressure_cmd', lambda m: commands.append(m.data),
                              10)
    probe.create_subscription(DiagnosticArray, '/diagnostics', diagnostics.append, 10)
    pubs = {name: probe.create_publisher(kind, topic, 10) for name, kind, topic in (
        ('angle', Float64, 'actuator/angle'), ('pressure', Float64, 'plant/pressure'),
        ('ref', Float64, 'actuator/angle_ref'), ('force', Float64, 'actuator/grip_force_ref'),
        ('grasp', Bool, 'actuator/grasp'))}
    assert spin_until(lambda: all(p.get_subscription_count() for p in pubs.values()), 10.0)
    nominal = node.grasp.estimator.params.actuator
    pubs['ref'].publish(Float64(data=2.0))
    pubs['force'].publish(Float64(data=0.3e-3))
    pubs['grasp'].publish(Bool(data=True))
    assert spin_until(lambda: node.grasp.force_ref_n == 0.3e-3 and node.grasp._grasp, 5.0)

    def sample(angle):
        count, stamp = len(commands), node._pairing.pressure_s
        pubs['pressure'].publish(Float64(data=nominal.dead_zone_pa
                                         + free_effective_pressure_pa(angle, nominal)))
        assert spin_until(lambda: node._pairing.pressure_s != stamp, 5.0)
        pubs['angle'].publish(Float64(data=angle))
        assert spin_until(lambda: len(commands) > count, 5.0)

    for k in range(5):
        sample(0.05 * k)
    assert node.grasp.state == 'approach'
    assert all(0.0 <= c <= 20e3 for c in commands)
    # a bad force reference is refused, the old one stays
    pubs['force'].publish(Float64(data=-1.0))
    assert not spin_until(lambda: node.grasp.force_ref_n != 0.3e-3, 0.3)
    # parameters: refused while grasping, and a bad value is refused anyway
    during = node.set_parameters([Parameter('force_limit_n', value=0.5e-3)])[0]
    assert not during.successful and 'between grasps' in during.reason
    assert not node.set_parameters([Parameter('max_pressure_pa', value=70e3)])[0].successful
    # the angles stop: 0 Pa within the watchdog time
    count = len(commands)
    assert spin_until(lambda: node.timed_out and len(commands) > count, 3.0)
    assert commands[-1] == 0.0
    assert spin_until(lambda: any(s.name.endswith(': grasp') and any(
        kv.key == 'grasp_state' and kv.value == 'approach' for kv in s.values)
        for d in diagnostics for s in d.status), 5.0)
    # stopping sends 0 Pa
    sample(0.3)
    assert not node.timed_out
    count = len(commands)
    node.on_shutdown()
    assert spin_until(lambda: len(commands) > count, 5.0) and commands[-1] == 0.0


def test_grasp_node_parameters_between_grasps(ros_context):
    context, executor, _ = ros_context
    node = GraspNode(context=context)
    executor.add_node(node)
    assert node.set_parameters([Parameter('force_limit_n', value=0.5e-3)])[0].successful
    assert node.grasp.params.force_limit_n == 0.5e-3
    described = node.describe_parameters(['force_limit_n', 'contact_on_n', 'max_pressure_pa'])
    assert all(d.description for d in described)
