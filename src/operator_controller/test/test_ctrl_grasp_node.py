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

"""The controller node in mode grasp over real rclpy, on a quasi-static plant in the probe.

The probe applies each command at once (plant/pressure, so the node's
AppliedMonitor sees it applied) and reports eq. (10)'s angle of it, stopped
at 2 rad by a rigid object, at 10 Hz. Checked: approach, contact, force
regulation, the switches in the log's diagnostics, parameters (refused during
a grasp, mode fixed, bad values), the watchdog's 0 Pa and 0 Pa on stop.
"""

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.parameter import Parameter
from std_msgs.msg import Bool, Float64

from actuator_model import angle_from_pressure_saturated
from actuator_model.grip import (free_effective_pressure_pa, pressure_moment_per_pa_m3,
                                 tip_motion_m_per_rad)
from operator_controller.controller_node import ControllerNode
from operator_controller.grasp_node import grasp_node

pytestmark = pytest.mark.node

THETA_C = 2.0
FORCE_N = 0.3e-3


class _Plant:
    """Quasi-static: the chamber holds the last command; the angle stops at THETA_C."""

    def __init__(self, actuator):
        self.actuator, self.pressure_pa = actuator, 0.0

    def angle(self):
        return min(float(angle_from_pressure_saturated(self.pressure_pa, self.actuator).value),
                   THETA_C)

    def force_n(self):
        a = self.actuator
        p_free = a.dead_zone_pa + free_effective_pressure_pa(THETA_C, a)
        return max(pressure_moment_per_pa_m3(a) * (self.pressure_pa - p_free)
                   / tip_motion_m_per_rad(THETA_C, a.length_m), 0.0) if self.angle() >= THETA_C \
            else 0.0


def _probe(context, node):
    import rclpy
    probe = rclpy.create_node('grasp_probe', context=context)
    seen = {'commands': [], 'diagnostics': [], 'force': [], 'contact': []}
    probe.create_subscription(Float64, 'actuator/pressure_cmd',
                              lambda m: seen['commands'].append(m.data), 10)
    probe.create_subscription(Float64, 'actuator/grip_force',
                              lambda m: seen['force'].append(m.data), 10)
    probe.create_subscription(Bool, 'actuator/contact',
                              lambda m: seen['contact'].append(m.data), 10)
    probe.create_subscription(DiagnosticArray, '/diagnostics', seen['diagnostics'].append, 10)
    pubs = {name: probe.create_publisher(kind, topic, 10) for name, kind, topic in (
        ('angle', Float64, 'actuator/angle'), ('pressure', Float64, 'plant/pressure'),
        ('ref', Float64, 'actuator/angle_ref'), ('force', Float64, 'actuator/grip_force_ref'),
        ('grasp', Bool, 'actuator/grasp'))}
    return probe, seen, pubs


def _diagnostic(seen, key):
    for array in reversed(seen['diagnostics']):
        for status in array.status:
            for kv in status.values:
                if kv.key == key:
                    return kv.value
    return None


def test_grasp_mode_approaches_grips_and_falls_to_zero(ros_context):
    context, executor, spin_until = ros_context
    node = grasp_node(context=context, parameter_overrides=[
        Parameter('watchdog_timeout_s', value=0.3)])
    executor.add_node(node)
    assert node.get_name() == 'grasp' and node.get_parameter('mode').value == 'grasp'
    probe, seen, pubs = _probe(context, node)
    executor.add_node(probe)
    plant = _Plant(node.controller.grasp.estimator.params.actuator)
    running = {'on': True}

    def tick():
        if running['on']:
            if seen['commands']:
                plant.pressure_pa = seen['commands'][-1]
            pubs['pressure'].publish(Float64(data=plant.pressure_pa))
            pubs['angle'].publish(Float64(data=plant.angle()))
    probe.create_timer(0.1, tick)
    assert spin_until(lambda: all(p.get_subscription_count() for p in pubs.values()), 10.0)
    pubs['ref'].publish(Float64(data=0.5))
    pubs['force'].publish(Float64(data=FORCE_N))
    # nothing asked: the angle loop tracks
    assert spin_until(lambda: abs(plant.angle() - 0.5) < 0.02, 20.0), plant.angle()
    loop = node.controller
    assert loop.grasp.state == 'track' and not any(seen['contact'])
    pubs['ref'].publish(Float64(data=THETA_C + 1.0))
    pubs['grasp'].publish(Bool(data=True))
    assert spin_until(lambda: loop.grasp.state == 'grip', 30.0), loop.grasp.events
    assert spin_until(lambda: any(seen['contact']), 5.0)
    # during the grasp: parameters refused, with the reason; the mode cannot change
    during = node.set_parameters([Parameter('grasp.force_limit_n', value=0.5e-3)])[0]
    assert not during.successful and 'between grasps' in during.reason
    assert not node.set_parameters([Parameter('mode', value='operator')])[0].successful
    assert spin_until(lambda: abs(plant.force_n() - FORCE_N) < 0.05 * FORCE_N, 10.0), \
        plant.force_n()
    limit_pa = node.get_parameter('p_max_pa').value
    assert all(0.0 <= c <= limit_pa for c in seen['commands'])
    assert spin_until(lambda: _diagnostic(seen, 'grasp_state') == 'grip', 5.0)
    assert 'contact at' in _diagnostic(seen, 'last_switch')
    # the angles stop: the controller's watchdog sends 0 Pa and abandons the grasp
    running['on'] = False
    count = len(seen['commands'])
    assert spin_until(lambda: len(seen['commands']) > count and seen['commands'][-1] == 0.0,
                      3.0)
    assert loop.grasp.state == 'track' and 'safe state' in loop.grasp.events[-1].reason
    # stopping sends 0 Pa
    running['on'] = True
    assert spin_until(lambda: seen['commands'][-1] > 0.0, 10.0)
    count = len(seen['commands'])
    node.on_shutdown()
    assert spin_until(lambda: len(seen['commands']) > count, 5.0) and seen['commands'][-1] == 0.0


def test_grasp_parameters_on_the_controller_node(ros_context):
    context, executor, _ = ros_context
    node = ControllerNode(context=context, parameter_overrides=[
        Parameter('mode', value='grasp'), Parameter('grasp.force_limit_n', value=0.4e-3)])
    executor.add_node(node)
    grasp = node.controller.grasp
    assert grasp.params.force_limit_n == 0.4e-3
    # the pressure limit of the grasp is the node's clamp (p_max_pa, read-only)
    assert grasp.params.max_pressure_pa == node.controller.params.max_pressure_pa
    assert grasp.params.max_pressure_pa <= node.get_parameter('p_max_pa').value
    assert node.set_parameters([Parameter('grasp.force_limit_n', value=0.5e-3)])[0].successful
    assert node.controller.grasp.params.force_limit_n == 0.5e-3
    bad = node.set_parameters([Parameter('grasp.contact_off_n', value=1.0)])[0]
    assert not bad.successful and 'contact_off_n' in bad.reason
    assert not node.set_parameters([Parameter('grasp.force_limit_n', value=1.0)])[0].successful
    assert not node.set_parameters([Parameter('p_max_pa', value=20e3)])[0].successful
    described = node.describe_parameters(['grasp.force_limit_n', 'grasp.contact_on_n'])
    assert all(d.description for d in described)


def test_other_modes_refuse_a_switch_to_grasp(ros_context):
    context, executor, _ = ros_context
    node = ControllerNode(context=context)
    executor.add_node(node)
    result = node.set_parameters([Parameter('mode', value='grasp')])[0]
    assert not result.successful and 'start-up only' in result.reason
    assert node.grasp_mode is None


def test_grasp_parameters_from_yaml(ros_context, tmp_path):
    """A `grasp:` mapping under ros__parameters sets the grasp.* parameters."""
    context, executor, _ = ros_context
    path = tmp_path / 'grasp.yaml'
    path.write_text('controller:\n  ros__parameters:\n    mode: grasp\n    grasp:\n'
                    '      force_limit_n: 0.00045\n      approach_rate_rad_s: 0.4\n')
    node = ControllerNode(context=context, cli_args=['--ros-args', '--params-file', str(path)])
    executor.add_node(node)
    grasp = node.controller.grasp
    assert node.get_parameter('mode').value == 'grasp'
    assert grasp.params.force_limit_n == 0.00045 and grasp.params.approach_rate_rad_s == 0.4
