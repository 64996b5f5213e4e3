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

"""Types named by a bag resolve only among interface packages of the ament index (pure)."""

import sys
from pathlib import Path

import pytest

from actuator_bags import message_types
from actuator_bags.message_types import (_RESOURCE, UnknownType, describe_type,
                                         index_prefixes, is_installed, message_class)


def interface_packages() -> list:
    """Every package the ament index lists as providing interfaces."""
    names = set()
    for prefix in index_prefixes():
        if (prefix / _RESOURCE).is_dir():
            names.update(p.name for p in (prefix / _RESOURCE).iterdir() if p.is_file())
    return sorted(names)


def test_installed_types_resolve_to_their_classes():
    from rcl_interfaces.srv import GetParameters
    from std_msgs.msg import Float64
    assert message_class('std_msgs/msg/Float64') is Float64
    assert message_class('rcl_interfaces/srv/GetParameters_Event') is GetParameters.Event
    assert is_installed('sensor_msgs/msg/Image') and not is_installed('sensor_msgs/msg/Nope')


def test_the_index_of_the_python_environment_is_searched():
    """The pip wheels register in <sys.prefix>/share/ament_index, which is found too.

    AMENT_PREFIX_PATH from colcon's setup scripts does not list it; a real install lists
    /opt/ros/<distro>.
    """
    prefixes = index_prefixes()
    resource = Path('share/ament_index/resource_index/rosidl_interfaces/std_msgs')
    assert any((p / resource).is_file() for p in prefixes)
    assert {'std_msgs', 'sensor_msgs', 'rosgraph_msgs'} <= set(interface_packages())


@pytest.mark.parametrize('msgtype, reason', [
    ('this/msg/Foo', "lists no interface package 'this'"),
    ('antigravity/msg/Fly', "lists no interface package 'antigravity'"),
    ('os/msg/path', "lists no interface package 'os'"),
    ('std_msgs/msg/NoSuchThing', "package 'std_msgs' has no interface msg/NoSuchThing"),
    ('std_msgs/msg/Float64;import os', 'is not a ROS 2 type name'),
    ('../../x/msg/Y', 'is not a ROS 2 type name'),
    ('std_msgs/sub/Float64', 'is not a ROS 2 type name'),
    ('this/Foo', "lists no interface package 'this'"),
    ('/Float64', 'is not a ROS 2 type name'),
])
def test_what_the_index_does_not_list_is_never_imported(msgtype, reason):
    module = msgtype.split('/')[0]
    sys.modules.pop(module, None) if module in ('this', 'antigravity') else None
    with pytest.raises(UnknownType, match=reason):
        message_class(msgtype)
    assert 'this' not in sys.modules and 'antigravity' not in sys.modules
    assert not is_installed(msgtype)


def test_a_type_without_its_middle_part_is_a_message_as_rosbag2_reads_it():
    """`pkg/Type` reads as `pkg/msg/Type`, as rosbag2_cpp's typesupport lookup reads it.

    Its own test bags name `test_msgs/BasicTypes`.
    """
    from std_msgs.msg import Float64
    assert message_class('std_msgs/Float64') is Float64 and is_installed('std_msgs/Float64')


def test_a_package_the_index_lists_whose_module_does_not_load_is_a_clear_error(monkeypatch):
    monkeypatch.setattr(message_types, '_interfaces',
                        lambda package: (Path('/nowhere'), frozenset({'msg/Thing.idl'})))
    with pytest.raises(UnknownType, match='its Python module does not load'):
        message_class('no_module_here/msg/Thing')


def test_definitions_of_types_outside_rosbags_store_come_from_installed_msg_files():
    if not is_installed('test_msgs/msg/Nested'):
        pytest.skip('test_msgs is not installed here')
    msgdef, rihs01 = describe_type('test_msgs/msg/Nested')
    assert msgdef.startswith('test_msgs/BasicTypes basic_types_value')
    assert 'MSG: test_msgs/BasicTypes' in msgdef and rihs01.startswith('RIHS01_')
    with pytest.raises(UnknownType, match='no definition'):
        describe_type('no_such_pkg/msg/Thing')
