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

"""PlantNode with an object: plant/grip_force_true, object parameters at run time."""

import pytest
from rclpy.parameter import Parameter
from std_msgs.msg import Float64

from actuator_model import TABLE1
from actuator_model.grip import (contact_geometry, free_effective_pressure_pa, head_on_disc,
                                 pressure_moment_per_pa_m3)
from actuator_ros_utils.qos import STATE_SUB_QOS
from plant_sim.plant_node import PlantNode

pytestmark = pytest.mark.node
L = TABLE1.length_m
DEAD_ZONE_PA = 2000.0  # the node's nominal dead zone


def test_plant_node_publishes_the_contact_force_and_takes_object_updates(ros_context):
    import rclpy
    context, executor, spin_until = ros_context
    obj = head_on_disc(1.0, 1e-3, L)
    plant = PlantNode(context=context, parameter_overrides=[
        Parameter('camera_rate_hz', value=50.0), Parameter('object_enabled', value=True),
        Parameter('object_along_m', value=obj.centre_along_m),
        Parameter('object_lateral_m', value=obj.centre_lateral_m),
        Parameter('object_radius_m', value=obj.radius_m)])
    executor.add_node(plant)
    probe = rclpy.create_node('grip_probe', context=context)
    executor.add_node(probe)
    forces = []
    probe.create_subscription(Float64, 'plant/grip_force_true', lambda m: forces.append(m.data),
                              STATE_SUB_QOS)
    command = probe.create_publisher(Float64, 'actuator/pressure_cmd', 10)
    pressure = DEAD_ZONE_PA + free_effective_pressure_pa(1.0, TABLE1) + 2000.0
    h = contact_geometry(1.0, L, obj).lever_arm_m
    expected = pressure_moment_per_pa_m3(TABLE1) * 2000.0 / h

    def pressing():
        command.publish(Float64(data=pressure))
        return forces and abs(forces[-1] - expected) < 1e-3 * expected
    assert spin_until(pressing, 10.0), forces[-3:]
    assert plant.simulator.angle_rad == pytest.approx(1.0, abs=1e-9)

    # an object placed across the straight body is refused with the reason, nothing changes
    bad = plant.set_parameters_atomically([Parameter('object_along_m', value=0.5 * L),
                                           Parameter('object_lateral_m', value=0.0)])
    assert not bad.successful and 'overlaps' in bad.reason
    assert plant.simulator.params.grip_object is not None
    assert plant.simulator.params.grip_object.centre_along_m == pytest.approx(
        obj.centre_along_m)
    # soft now: the body sinks in, the force stays that of the balance at the new angle
    assert plant.set_parameters([Parameter('object_rigid', value=False),
                                 Parameter('object_stiffness_n_per_m', value=20.0)])[0].successful
    assert plant.simulator.params.grip_object.stiffness_n_per_m == 20.0

    def sunk():
        command.publish(Float64(data=pressure))
        return plant.simulator.angle_rad > 1.0 + 1e-3 and forces and forces[-1] > 0.0
    assert spin_until(sunk, 10.0)
    # removed: no force any more, the body bends on
    assert plant.set_parameters([Parameter('object_enabled', value=False)])[0].successful

    def released():
        command.publish(Float64(data=pressure))
        return forces and forces[-1] == 0.0 and plant.simulator.angle_rad > 1.2
    assert spin_until(released, 10.0)
