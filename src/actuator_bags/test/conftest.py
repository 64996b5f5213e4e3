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

"""Fixtures of the bag tool tests: the rosbag2 bags (copies) and small bags written here."""

import pathlib
import shutil

import numpy as np
import pytest
import yaml
from rosbags.typesys import Stores, get_typestore

from actuator_bags.bag_format import TopicInfo, qos_from_values
from actuator_bags.bag_writer import SplitBagWriter

DATA = pathlib.Path(__file__).resolve().parent / 'data' / 'rosbag2_bags'
STORE = get_typestore(Stores.ROS2_JAZZY)
FLOAT64 = 'std_msgs/msg/Float64'
T0_NS = 1_700_000_000_000_000_000
RELIABLE = qos_from_values(1, 10, 1, 2)          # keep last 10, reliable, volatile


def _float_msg(value):
    return STORE.serialize_cdr(STORE.types[FLOAT64](data=float(value)), FLOAT64)


def _metadata_counts(bag_dir):
    """Per-topic counts as metadata.yaml says, read with plain YAML (not our parser)."""
    meta = yaml.safe_load((pathlib.Path(bag_dir) / 'metadata.yaml').read_text())
    info = meta['rosbag2_bagfile_information']
    return {t['topic_metadata']['name']: t['message_count']
            for t in info['topics_with_message_count']}


@pytest.fixture(scope='session')
def float_msg():
    """Serialize a std_msgs/Float64 of `value`."""
    return _float_msg


@pytest.fixture(scope='session')
def metadata_counts():
    """{topic: count} of a bag as its metadata.yaml says (plain YAML)."""
    return _metadata_counts


@pytest.fixture(scope='session')
def shared_bags(tmp_path_factory):
    """Copy the rosbag2 bags once per session (tests that change a bag copy it again)."""
    root = tmp_path_factory.mktemp('rosbag2_bags')
    shutil.copytree(DATA, root, dirs_exist_ok=True)
    return root


@pytest.fixture
def bag_copy(shared_bags, tmp_path):
    """copy(name) -> a private copy of one rosbag2 bag in tmp_path."""
    def copy(name):
        target = tmp_path / name.replace('/', '_')
        shutil.copytree(shared_bags / name, target)
        return target
    return copy


@pytest.fixture
def float_bag():
    """Give a writer of Float64 bags: write(path, spacing_s, ...) -> offsets_s.

    write(path, spacing_s, topics=('/a',), storage='mcap', qos=RELIABLE, types=None)
    writes message value i at T0 + cumsum(spacing) on every topic (the k-th topic 1 ns
    after the (k-1)-th); `types` maps a topic to another type name, whose payload is then
    a Float64 all the same (for types that are not installed).
    """
    def write(path, spacing_s, topics=('/a',), storage='mcap', qos=RELIABLE, types=None,
              **writer_args):
        types = dict(types or {})
        writer = SplitBagWriter(path, storage, **writer_args)
        writer.open()
        msgdef, rihs01 = STORE.generate_msgdef(FLOAT64, ros_version=2)[0], \
            STORE.hash_rihs01(FLOAT64)
        for topic in topics:
            writer.add_topic(TopicInfo(topic, types.get(topic, FLOAT64), (qos,), msgdef,
                                       rihs01))
        offsets = np.concatenate([[0.0], np.cumsum(spacing_s)])
        stamps = T0_NS + np.round(offsets * 1e9).astype(np.int64)
        for i, stamp in enumerate(stamps):
            for k, topic in enumerate(topics):
                writer.write(topic, int(stamp) + k, _float_msg(i))
        writer.close()
        return offsets
    return write


@pytest.fixture
def play_here(ros_context):
    """play(options, should_stop=None, timeout_s=60) -> (PlayResult, received, player).

    The player runs in this process on its own rclpy Context (its own DDS
    participant) in a thread; a subscriber per played topic (raw, keep-all, the
    publisher's reliability) on the test's context receives. Playback starts
    only once both sides have matched: every subscription saw its publisher
    (matched event) and every publisher counts its subscription, so no message
    depends on how fast discovery happens. `received` maps topic ->
    [(monotonic time, bytes)].
    """
    import threading
    import time

    import rclpy
    from rclpy.event_handler import SubscriptionEventCallbacks
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile

    from actuator_bags.player import Player

    context, executor, spin_until = ros_context
    player_context = rclpy.Context()
    rclpy.init(context=player_context)
    made = []

    def play(options, should_stop=None, timeout_s=60.0):
        player_node = rclpy.create_node('bag_player', context=player_context)
        made.append(player_node)
        player = Player(player_node, options)
        sub_node = rclpy.create_node('bag_receiver', context=context)
        executor.add_node(sub_node)
        received, matched = {}, {}
        for topic, pub in player.publishers.items():
            received[topic], matched[topic] = [], 0

            def on_message(data, topic=topic):
                received[topic].append((time.monotonic(), bytes(data)))

            def on_matched(info, topic=topic):
                matched[topic] = info.current_count
            qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=1,
                             reliability=pub.qos_profile.reliability,
                             durability=DurabilityPolicy.VOLATILE)
            sub_node.create_subscription(
                pub.msg_type, topic, on_message, qos, raw=True,
                event_callbacks=SubscriptionEventCallbacks(matched=on_matched))
        assert spin_until(lambda: all(matched.values()) and all(
            p.get_subscription_count() > 0 for p in player.publishers.values()), 20.0), \
            f'not matched: {matched}'
        halt = threading.Event()       # set when the test is done waiting
        thread = threading.Thread(target=player.run, daemon=True, kwargs={
            'should_stop': lambda: halt.is_set() or bool(should_stop and should_stop(received))})
        thread.start()
        try:
            spin_until(lambda: not thread.is_alive(), timeout_s)
            spin_until(lambda: all(len(received[t]) >= n
                                   for t, n in player.result.published.items()), 5.0)
        finally:
            halt.set()
            thread.join(timeout=5.0)
            player.close()
        return player.result, received, player

    try:
        yield play
    finally:
        for node in made:
            node.destroy_node()
        rclpy.try_shutdown(context=player_context)
