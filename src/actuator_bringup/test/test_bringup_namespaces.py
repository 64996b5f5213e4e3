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

"""Two actuators side by side in one domain, /arm1 and /arm2, over real processes.

One graph serves both tests: plant, estimator and controller per arm, started
with the command lines the experiment runner builds (`node_commands`: the
packages' shipped parameter files, keyed `/**`, then the scenario's overrides,
under `-r __ns:=/armN`).

- The values that took effect, read back through each node's parameter
  service, are those of the files: every key of plant.yaml, estimator.yaml,
  operator.yaml and baseline_pi.yaml (whose `mode: pi` differs from the
  controller's default), then the runner's override files, each with a value
  that differs from the node's default. A file keyed by a bare node name,
  which a namespaced node ignores, fails here.
- Different references (2.0 and 3.0 rad): each arm settles at its own, and
  each plant's pressure is its own controller's command, not the other's.
"""

import math

import pytest

from actuator_bringup.graphs import node_commands
from angle_estimator import estimator_node
from operator_controller import controller_node
from plant_sim import plant_node
from actuator_bringup.processes import ManagedProcess, stop_all
from actuator_bringup.scenario import load_scenario, package_config, parameters_in_file
from actuator_ros_utils import topics

NOMINAL_E_PA = 960000.0
BAND_RAD = 0.03
ARMS = {
    # namespace: (scenario, overrides of plant, estimator, controller; reference)
    '/arm1': ('paper', {'seed': 7}, {'warn_period_s': 5.0}, {'watchdog_timeout_s': 1.0}, 3.0),
    '/arm2': ('baseline_pi', {'youngs_modulus_pa': 1.1 * NOMINAL_E_PA}, {'warn_period_s': 4.0},
              {}, 2.0),
}
DEFAULTS = {node: {spec.name: spec.default for spec in module.SPECS} for node, module in (
    ('plant', plant_node), ('estimator', estimator_node), ('controller', controller_node))}
SHIPPED = {'plant': ('plant_sim', 'plant.yaml'),
           'estimator': ('angle_estimator', 'estimator.yaml')}


def file_values(scenario, node):
    """(shipped file's values, the scenario's overrides) for `node`; the overrides win."""
    if node == 'controller':
        shipped = parameters_in_file(package_config('operator_controller',
                                                    scenario.controller_config), node)
    else:
        shipped = parameters_in_file(package_config(*SHIPPED[node]), node)
    return shipped, dict(getattr(scenario, node))


@pytest.fixture(scope='module')
def arms(tmp_path_factory):
    import os
    scenarios, procs = {}, []
    try:
        for ns, (name, plant, estimator, controller, _ref) in ARMS.items():
            base = load_scenario(name)
            scenario = base.replace(plant=dict(base.plant, **plant),
                                    estimator=dict(base.estimator, **estimator),
                                    controller=controller)   # replaces the scenario's
            scenarios[ns] = scenario
            tmp = tmp_path_factory.mktemp(ns.strip('/'))
            for node, argv in node_commands(scenario, tmp, ns).items():
                procs.append(ManagedProcess(f'{ns}/{node}', argv, dict(os.environ),
                                            tmp / f'{node}.log'))
        yield scenarios, procs
    finally:
        stop_all(procs)


def _parameters(node, spin_until, remote, names):
    from rclpy.parameter import parameter_value_to_python
    from rclpy.parameter_client import AsyncParameterClient
    client = AsyncParameterClient(node, remote)
    assert spin_until(client.services_are_ready, 30.0), f'{remote}: no parameter services'
    # Asked again every 5 s, up to 30 s: the server can take a request before its reply
    # writer has matched this client's reader, and that reply is lost (seen once on an idle
    # machine running the suite on three workers: no reply within 10 s of one request).
    for _attempt in range(6):
        future = client.get_parameters(list(names))
        if spin_until(future.done, 5.0):
            break
    assert future.done(), f'{remote}: get_parameters timed out (6 requests in 30 s)'
    return {n: parameter_value_to_python(v) for n, v in zip(names, future.result().values)}


@pytest.mark.process
def test_namespaced_nodes_take_the_values_of_the_shipped_files(arms, ros_context):
    import rclpy
    scenarios, procs = arms
    context, executor, spin_until = ros_context
    node = rclpy.create_node('param_reader', context=context)
    executor.add_node(node)
    for ns, scenario in scenarios.items():
        for remote in ('plant', 'estimator', 'controller'):
            shipped, overrides = file_values(scenario, remote)
            expected = dict(shipped, **overrides)
            # The check has teeth only if the node's defaults would not pass it.
            assert any(DEFAULTS[remote].get(k) != v for k, v in expected.items()), (ns, remote)
            got = _parameters(node, spin_until, f'{ns}/{remote}', sorted(expected))
            for name, value in expected.items():
                if isinstance(value, float):
                    assert math.isclose(got[name], value, rel_tol=1e-12), (ns, remote, name)
                else:
                    assert got[name] == value, (ns, remote, name)
    # baseline_pi.yaml alone sets mode pi on /arm2 (no override): the shipped file applied.
    assert 'mode' not in scenarios['/arm2'].controller
    assert file_values(scenarios['/arm2'], 'controller')[0]['mode'] == 'pi' != DEFAULTS[
        'controller']['mode']
    assert all(p.running() for p in procs), [p.log_tail() for p in procs if not p.running()]


@pytest.mark.process
def test_two_arms_track_their_own_references_without_crosstalk(arms, ros_context):
    import rclpy
    from std_msgs.msg import Float64

    from actuator_ros_utils.qos import REFERENCE_PUB_QOS, STATE_SUB_QOS
    _scenarios, procs = arms
    context, executor, spin_until = ros_context
    node = rclpy.create_node('arms_probe', context=context)
    executor.add_node(node)
    last, in_band = {}, {ns: 0 for ns in ARMS}

    def keep(key):
        def on_message(msg):
            last[key] = float(msg.data)
            ns, topic = key
            if topic == topics.ANGLE_TRUE:      # consecutive camera samples within the band
                in_band[ns] = in_band[ns] + 1 if abs(msg.data - ARMS[ns][-1]) < BAND_RAD else 0
        return on_message

    refs = {}
    for ns in ARMS:
        refs[ns] = node.create_publisher(Float64, f'{ns}/{topics.ANGLE_REF}', REFERENCE_PUB_QOS)
        for topic in (topics.ANGLE_TRUE, topics.PRESSURE_TRUE, topics.PRESSURE_CMD):
            node.create_subscription(Float64, f'{ns}/{topic}', keep((ns, topic)), STATE_SUB_QOS)
    for ns, (*_rest, reference) in ARMS.items():
        refs[ns].publish(Float64(data=reference))       # transient local: late joiners get it
    # 1 s in the band at 10 Hz on both arms: a plant driven by both controllers would not hold.
    assert spin_until(lambda: min(in_band.values()) >= 10, 40.0), (
        last, in_band, [p.log_tail() for p in procs])
    samples = [dict(last)]
    for ns, other in (('/arm1', '/arm2'), ('/arm2', '/arm1')):
        plant_pa = samples[-1][(ns, topics.PRESSURE_TRUE)]
        own_pa = samples[-1][(ns, topics.PRESSURE_CMD)]
        other_pa = samples[-1][(other, topics.PRESSURE_CMD)]
        assert abs(plant_pa - own_pa) < 300.0, (ns, plant_pa, own_pa)   # regulator settled
        assert abs(plant_pa - other_pa) > 2000.0, (ns, plant_pa, other_pa)
        for topic in (topics.IMAGE, topics.ANGLE, topics.PRESSURE_CMD, topics.ANGLE_TRUE):
            pubs = node.get_publishers_info_by_topic(f'{ns}/{topic}')
            assert [(p.node_namespace, p.node_name) for p in pubs] == [
                (ns, {topics.IMAGE: 'plant', topics.ANGLE: 'estimator',
                      topics.PRESSURE_CMD: 'controller', topics.ANGLE_TRUE: 'plant'}[topic])]
    assert all(p.running() for p in procs)
