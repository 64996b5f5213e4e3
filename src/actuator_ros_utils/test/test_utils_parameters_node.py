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

import pytest
from rclpy.parameter import Parameter

from actuator_ros_utils.param_spec import ParamSpec
from actuator_ros_utils.parameters import declare_parameters, make_set_parameters_callback

SPECS = [ParamSpec('kp', 1.0, 'gain', unit='1', min_value=0.0, max_value=10.0),
         ParamSpec('mode', 'a', 'mode', choices=('a', 'b'))]


@pytest.mark.node
def test_declared_ranges_and_runtime_rejection(ros_context):
    import rclpy
    context, executor, _ = ros_context
    node = rclpy.create_node('utils_test', context=context)
    executor.add_node(node)
    applied = {}
    values = declare_parameters(node, SPECS)
    assert values == {'kp': 1.0, 'mode': 'a'}

    def apply(updates):
        if updates.get('kp') == 7.0:
            return 'seven is refused by the node'
        applied.update(updates)
        return None

    node.add_on_set_parameters_callback(make_set_parameters_callback(SPECS, apply))
    desc = node.describe_parameter('kp')
    assert desc.floating_point_range[0].to_value == 10.0 and 'gain' in desc.description
    ok = node.set_parameters([Parameter('kp', value=2.0)])[0]
    assert ok.successful and applied == {'kp': 2.0}
    bad = node.set_parameters([Parameter('mode', value='c')])[0]
    assert not bad.successful and 'one of a, b' in bad.reason
    refused = node.set_parameters([Parameter('kp', value=7.0)])[0]
    assert not refused.successful and 'seven' in refused.reason
    assert node.get_parameter('kp').value == 2.0 and applied == {'kp': 2.0}


@pytest.mark.node
def test_override_outside_range_refuses_to_start(ros_context):
    import rclpy
    context, _, _ = ros_context
    node = rclpy.create_node('utils_override', context=context,
                             parameter_overrides=[Parameter('mode', value='z')])
    with pytest.raises(ValueError, match='mode'):
        declare_parameters(node, SPECS)
    node.destroy_node()


@pytest.mark.node
@pytest.mark.parametrize('name, hint', [('kpp', "did you mean kp"), ('bogus', 'bogus')])
def test_unknown_override_refuses_to_start_with_the_closest_names(ros_context, name, hint):
    import rclpy
    context, _, _ = ros_context
    node = rclpy.create_node('utils_unknown', context=context,
                             parameter_overrides=[Parameter(name, value=1.0)])
    with pytest.raises(ValueError, match='unknown parameter for node /utils_unknown') as err:
        declare_parameters(node, SPECS)
    assert hint in str(err.value) and repr(name) in str(err.value)
    node.destroy_node()


@pytest.mark.node
def test_rclpy_own_parameters_and_numpy_values_are_accepted(ros_context):
    import numpy as np
    import rclpy
    context, _, _ = ros_context
    node = rclpy.create_node('utils_known', context=context,
                             parameter_overrides=[Parameter('use_sim_time', value=False),
                                                  Parameter('kp', value=3.0)])
    assert declare_parameters(node, SPECS) == {'kp': 3.0, 'mode': 'a'}
    node.destroy_node()
    # Values computed with numpy (the analysis path) pass the same checks.
    from actuator_ros_utils.param_spec import check_value
    assert check_value(SPECS[0], np.float64(3.0)) is None
