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

"""The launch file (launch/launch_ros are not installable here): everything it names exists.

Parsed with `ast`: every Node(package=..., executable=...) must resolve the
way `ros2 run` resolves it, every config file it names must be installed in
the package it is taken from, and every scenario it can load must name an
installed controller config.
"""

import ast
import pathlib

import pytest

from actuator_bringup.executables import resolve_executable
from actuator_bringup.scenario import available_scenarios, load_scenario, package_config

LAUNCH = pathlib.Path(__file__).resolve().parents[1] / 'launch' / 'experiment.launch.py'


def calls(tree, name):
    return [n for n in ast.walk(tree) if isinstance(n, ast.Call)
            and getattr(n.func, 'id', getattr(n.func, 'attr', None)) == name]


@pytest.fixture(scope='module')
def tree():
    return ast.parse(LAUNCH.read_text(), filename=str(LAUNCH))


def test_launch_file_defines_generate_launch_description(tree):
    names = [n.name for n in tree.body if isinstance(n, ast.FunctionDef)]
    assert 'generate_launch_description' in names


def test_every_node_executable_exists(tree):
    nodes = calls(tree, 'Node')
    found = set()
    for node in nodes:
        kw = {k.arg: k.value for k in node.keywords}
        package, executable = ast.literal_eval(kw['package']), ast.literal_eval(kw['executable'])
        assert resolve_executable(package, executable)
        found.add((package, executable))
    assert found == {('plant_sim', 'plant'), ('angle_estimator', 'estimator'),
                     ('operator_controller', 'controller'), ('actuator_bags', 'record'),
                     ('actuator_bringup', 'estimator_controller')}


def test_every_config_file_named_is_installed(tree):
    named = []
    for call in calls(tree, '_share_config'):
        args = [a for a in call.args]
        if all(isinstance(a, ast.Constant) for a in args):
            named.append((args[0].value, args[1].value))
    assert ('plant_sim', 'plant.yaml') in named
    assert ('angle_estimator', 'estimator.yaml') in named
    assert ('actuator_bringup', 'fastdds_shm.xml') in named
    for package, filename in named:
        assert package_config(package, filename).is_file()


@pytest.mark.parametrize('name', available_scenarios())
def test_every_scenario_names_an_installed_controller_config(name):
    scenario = load_scenario(name)
    assert scenario.controller_config
    assert package_config('operator_controller', scenario.controller_config).is_file()
    for other in scenario.compare_with + scenario.followed_by:
        load_scenario(other)


def test_default_scenario_argument_exists(tree):
    for call in calls(tree, 'DeclareLaunchArgument'):
        if ast.literal_eval(call.args[0]) == 'scenario':
            default = ast.literal_eval({k.arg: k.value for k in call.keywords}['default_value'])
            assert default in available_scenarios()
            return
    pytest.fail('no scenario launch argument')


def test_every_node_runs_in_the_namespace_argument(tree):
    declared = {ast.literal_eval(c.args[0]) for c in calls(tree, 'DeclareLaunchArgument')}
    assert 'namespace' in declared
    for node in calls(tree, 'Node'):
        kw = {k.arg: k.value for k in node.keywords}
        assert 'namespace' in kw, ast.literal_eval(kw['executable'])
        ns = kw['namespace']
        # LaunchConfiguration('namespace') directly or through the local variable bound to it
        if isinstance(ns, ast.Call):
            assert ast.literal_eval(ns.args[0]) == 'namespace'
        else:
            assert isinstance(ns, ast.Name) and ns.id == 'namespace'


def test_composed_argument_starts_one_unnamed_process_for_estimator_and_controller(tree):
    """composed:=true starts estimator_controller without name=.

    A launch name would rename both nodes of the process to one name (their parameters and
    services would collide).
    """
    declared = {ast.literal_eval(c.args[0]) for c in calls(tree, 'DeclareLaunchArgument')}
    assert 'composed' in declared
    composed = [node for node in calls(tree, 'Node')
                if ast.literal_eval({k.arg: k.value for k in node.keywords}['executable'])
                == 'estimator_controller']
    assert len(composed) == 1
    assert 'name' not in {k.arg for k in composed[0].keywords}
