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

"""What the recorder selects and how it subscribes (pure, ros2 bag record's rules)."""

import pytest

from actuator_bags.recording import (BEST_EFFORT, RELIABLE, TRANSIENT_LOCAL, VOLATILE,
                                     Decimator, RecordOptions, TopicSelection, is_hidden,
                                     subscription_qos)

F64, IMG = 'std_msgs/msg/Float64', 'sensor_msgs/msg/Image'


@pytest.mark.parametrize('options, name, msgtype, want', [
    (dict(topics=('a',)), '/a', F64, True),
    (dict(topics=('a',)), '/b', F64, False),
    (dict(topics=('_hidden/x',)), '/_hidden/x', F64, True),          # named: recorded
    (dict(all_topics=True), '/b', F64, True),
    (dict(all_topics=True), '/rosout', 'rcl_interfaces/msg/Log', True),   # as ros2 bag -a
    (dict(all_topics=True), '/x/_action/status', F64, False),          # hidden
    (dict(all_topics=True, include_hidden_topics=True), '/x/_action/status', F64, True),
    (dict(regex='^/cam'), '/camera/image_raw', IMG, True),
    (dict(regex='^/cam'), '/actuator/angle', F64, False),
    (dict(all_topics=True, exclude_regex='angle'), '/actuator/angle', F64, False),
    (dict(all_topics=True, exclude_topics=('actuator/angle',)), '/actuator/angle', F64, False),
    (dict(topics=('a',), exclude_topic_types=(F64,)), '/a', F64, False),
    (dict(all_topics=True, exclude_topic_types=(IMG,)), '/camera/image_raw', IMG, False),
])
def test_topic_selection(options, name, msgtype, want):
    assert TopicSelection(RecordOptions(**options)).wanted(name, msgtype) is want


def test_names_are_resolved_by_the_node():
    selection = TopicSelection(RecordOptions(topics=('value',)), lambda n: '/ns/' + n)
    assert selection.wanted('/ns/value', F64) and not selection.wanted('/value', F64)


def test_options_need_something_to_record():
    with pytest.raises(ValueError, match='name topics'):
        RecordOptions()
    with pytest.raises(ValueError, match='need --all or --regex'):
        RecordOptions(topics=('a',), exclude_regex='x')
    assert RecordOptions(topics=('a',), output='out').bag_dir() == 'out'
    assert RecordOptions(topics=('a',)).bag_dir().startswith('rosbag2_')


@pytest.mark.parametrize('offers, want', [
    ([(RELIABLE, VOLATILE)], (True, False)),
    ([(RELIABLE, VOLATILE), (BEST_EFFORT, VOLATILE)], (False, False)),
    ([(RELIABLE, TRANSIENT_LOCAL)], (True, True)),
    ([(RELIABLE, TRANSIENT_LOCAL), (RELIABLE, VOLATILE)], (True, False)),
    ([], (False, False)),
])
def test_subscription_qos_adapts_to_every_publisher(offers, want):
    assert subscription_qos(offers) == want


def test_image_decimation_keeps_every_nth_and_the_first():
    selection = TopicSelection(RecordOptions(all_topics=True, image_decimation=3))
    assert selection.decimation(IMG) == 3 and selection.decimation(F64) == 1
    decimator = Decimator()
    assert [decimator.keep('/img', 3) for _ in range(7)] == [True, False, False, True, False,
                                                            False, True]
    assert decimator.received == {'/img': 7}


def test_hidden_names():
    assert is_hidden('/_x') and is_hidden('/a/_b/c') and not is_hidden('/a/b_c')
