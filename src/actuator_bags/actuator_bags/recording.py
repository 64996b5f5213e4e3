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

"""What the recorder records and how it subscribes (no rclpy).

`RecordOptions` holds what `record` was asked to do; `TopicSelection`
decides per discovered topic (name and type) whether to record it, as
`ros2 bag record` does: named topics always (unless their type is excluded),
`--all`/`--regex` every visible topic (no name component starting with `_`,
unless --include-hidden-topics), minus --exclude-regex, --exclude-topics and
--exclude-topic-types. `--compression-mode`/`--compression-format` are
checked as ros2bag checks them (a format needs a mode, a mode a format).
`subscription_qos` is rosbag2's
`adapt_request_to_offers`: reliable only if every publisher offers reliable,
transient local only if every one does.
"""

from __future__ import annotations

import re
import time
from dataclasses import dataclass, field

from actuator_bags.bag_format import IMAGE_TYPES
from actuator_bags.compression import FORMATS, MODES, Compression

RELIABLE, BEST_EFFORT = 1, 2          # rmw reliability enum values
TRANSIENT_LOCAL, VOLATILE = 1, 2      # rmw durability enum values


@dataclass(frozen=True)
class RecordOptions:
    output: str = ''
    storage: str = 'mcap'
    topics: tuple = ()
    all_topics: bool = False
    regex: str = ''
    exclude_regex: str = ''
    exclude_topics: tuple = ()
    exclude_topic_types: tuple = ()
    include_hidden_topics: bool = False
    max_bag_duration_s: float = 0.0          # 0: no split by duration
    max_bag_size: int = 0                    # 0: no split by size [bytes]
    use_sim_time: bool = False
    image_decimation: int = 1
    queue_depth: int = 100
    flush_period_s: float = 1.0
    polling_interval_ms: int = 100
    node_name: str = 'recorder'
    custom_data: dict = field(default_factory=dict)
    compression_mode: str = 'none'           # none, file, message (as ros2 bag record)
    compression_format: str = ''             # zstd; required with a mode, refused without

    def __post_init__(self):
        if not (self.topics or self.all_topics or self.regex):
            raise ValueError('name topics, or use --all or --regex')
        if (self.exclude_regex or self.exclude_topics) and not (self.all_topics or self.regex):
            raise ValueError('--exclude-regex and --exclude-topics need --all or --regex')
        if self.compression_mode not in MODES:
            raise ValueError(f"--compression-mode '{self.compression_mode}': use one of "
                             f'{", ".join(MODES)}')
        if self.compression_mode == 'none' and self.compression_format:
            raise ValueError('cannot specify --compression-format without --compression-mode '
                             'file or message (as ros2 bag record)')
        if self.compression_mode != 'none' and self.compression_format not in FORMATS:
            raise ValueError(f'--compression-mode {self.compression_mode} needs '
                             f'--compression-format {" or ".join(FORMATS)}')

    def compression(self) -> Compression:
        return Compression(self.compression_mode,
                           self.compression_format if self.compression_mode != 'none' else '')

    def bag_dir(self) -> str:
        """Return the output, or a timestamped folder as `ros2 bag record` names it."""
        return self.output or time.strftime('rosbag2_%Y_%m_%d-%H_%M_%S')


def is_hidden(name: str) -> bool:
    """ROS hides topics with a name component starting with '_' (rcl's convention)."""
    return any(part.startswith('_') for part in name.split('/') if part)


class TopicSelection:
    """Which discovered topics to record; `resolve` turns relative names into full ones."""

    def __init__(self, options: RecordOptions, resolve=lambda n: n if n.startswith('/')
                 else '/' + n):
        self.options = options
        self.names = {resolve(t) for t in options.topics}
        self.excluded_names = {resolve(t) for t in options.exclude_topics}
        self.regex = re.compile(options.regex) if options.regex else None
        self.exclude = re.compile(options.exclude_regex) if options.exclude_regex else None

    def excluded_type(self, msgtype: str) -> bool:
        return msgtype in self.options.exclude_topic_types

    def wanted(self, name: str, msgtype: str) -> bool:
        if self.excluded_type(msgtype):
            return False
        if name in self.names:
            return True
        if not (self.options.all_topics or self.regex):
            return False
        if is_hidden(name) and not self.options.include_hidden_topics:
            return False
        if name in self.excluded_names or (self.exclude and self.exclude.search(name)):
            return False
        return self.options.all_topics or bool(self.regex.search(name))

    def decimation(self, msgtype: str) -> int:
        """Keep every N-th message of image topics (--image-decimation), all of the rest."""
        return self.options.image_decimation if msgtype in IMAGE_TYPES else 1


def subscription_qos(offers) -> tuple:
    """Return (reliable, transient_local) to request from publishers offering these values.

    The values are (reliability, durability) rmw enums; adapted as rosbag2 adapts its
    subscriptions.
    """
    offers = list(offers)
    reliable = bool(offers) and all(r == RELIABLE for r, _ in offers)
    transient = bool(offers) and all(d == TRANSIENT_LOCAL for _, d in offers)
    return reliable, transient


class Decimator:
    """Counts messages per topic and says which to keep (every N-th, the first kept)."""

    def __init__(self):
        self.received = {}

    def keep(self, topic: str, every: int) -> bool:
        n = self.received.get(topic, 0)
        self.received[topic] = n + 1
        return n % every == 0
