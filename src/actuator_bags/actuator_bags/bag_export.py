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

"""Numeric topics of a bag as time series and CSV (no rclpy).

Exported are the topics whose type is a std_msgs number (`Float64`,
`Float32`, `Int8` ... `UInt64`, `Bool`: one `data` field), named without
the leading '/' and relative to a namespace if one is given. Time is the
bag's receive time in seconds from t0: the first message of the first of
`t0_topics` that the bag has, else the first exported message.
"""

from __future__ import annotations

import csv
import re
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from actuator_bags.bag_format import BagError, full_type_name
from actuator_bags.bag_reader import Bag
from actuator_bags.message_types import typestore_for

NUMBER_TYPES = frozenset(f'std_msgs/msg/{n}' for n in (
    'Float64', 'Float32', 'Int8', 'Int16', 'Int32', 'Int64', 'UInt8', 'UInt16', 'UInt32',
    'UInt64', 'Bool'))


class NothingToExport(BagError):
    """The bag has no topic (or no message) of the types asked for."""


@dataclass
class Signals:
    """Hold the numeric signals of one bag: topic (no leading '/') -> (time_s, values).

    `stamps_s` holds, for each topic asked for as a header topic, the header stamps of its
    messages [s since t0] in the order received (read in the same pass as the numbers).
    """

    name: str
    t0_ns: int
    series: dict
    warnings: tuple = ()     # counts read that disagree with metadata.yaml
    stamps_s: dict = field(default_factory=dict)

    def get(self, topic: str):
        return self.series.get(topic, (np.empty(0), np.empty(0)))

    def has(self, topic: str) -> bool:
        return topic in self.series and self.series[topic][0].size > 0


def relative_name(topic: str, namespace: str = '') -> str:
    """Return a topic name relative to `namespace` ('/arm1/actuator/angle' -> 'actuator/angle')."""
    prefix = namespace.strip('/') + '/' if namespace.strip('/') else ''
    name = topic.lstrip('/')
    return name[len(prefix):] if prefix and name.startswith(prefix) else name


def load_signals(bag_dir, name: str | None = None, t0_topics=(), types=NUMBER_TYPES,
                 topics=None, namespace: str = '', header_topics=()) -> Signals:
    """Read every topic of `types` (of `topics`, if given) as arrays, time 0 as the module says.

    header_topics: topics (relative to `namespace`) whose messages start with a
    std_msgs/Header; their header stamps go into `Signals.stamps_s`, read in the same
    pass (none if the bag lacks the topic). BagError (one line, naming what the bag has)
    if there is nothing to load or a file is damaged; counts read that disagree with
    metadata.yaml are in `warnings`.
    """
    bag_dir = Path(bag_dir)
    with Bag(bag_dir) as bag:
        chosen = {n: t for n, t in bag.topics.items() if t.msgtype in types
                  and (topics is None or n in topics or relative_name(n, namespace) in topics)}
        if not chosen:
            has = ', '.join(f'{n} ({t.msgtype})' for n, t in sorted(bag.topics.items()))
            raise NothingToExport(f'{bag_dir} has no topic to export (numbers: std_msgs Float64, '
                           f'Float32, Int*, UInt*, Bool); it has: {has or "no topics"}')
        stamped = {full: bag.topics[full] for full in (_full_name(t, namespace)
                                                       for t in header_topics)
                   if full in bag.topics and full not in chosen}
        store = typestore_for([*chosen.values(), *stamped.values()])
        raw = {relative_name(n, namespace): ([], []) for n in chosen}
        headers = {relative_name(n, namespace): [] for n in stamped}
        read = {}
        for msg in bag.messages({**chosen, **stamped}):
            if msg.topic in stamped:
                headers[relative_name(msg.topic, namespace)].append(
                    _header_stamp_ns(store, bag_dir, msg))
                continue
            read[msg.topic] = read.get(msg.topic, 0) + 1
            try:
                value = float(store.deserialize_cdr(msg.data, msg.msgtype).data)
            except Exception as exc:  # noqa: BLE001 - damaged bytes: say which message
                raise BagError(f'{bag_dir}: cannot decode the {msg.msgtype} message on '
                               f'{msg.topic} at {msg.timestamp_ns} ns ({exc})') from exc
            stamps, values = raw[relative_name(msg.topic, namespace)]
            stamps.append(msg.timestamp_ns)
            values.append(value)
        mismatches = bag.count_mismatches(read, chosen)
    if not any(s for s, _ in raw.values()):
        raise NothingToExport(f'{bag_dir}: its number topics ({", ".join(sorted(chosen))}) '
                              'hold no '
                       'messages')
    firsts = {t: s[0] for t, (s, _) in raw.items() if s}
    t0 = next((firsts[relative_name(t, namespace)] for t in t0_topics
               if relative_name(t, namespace) in firsts), min(firsts.values()))
    series = {t: ((np.asarray(s, dtype=np.int64) - t0) * 1e-9, np.asarray(v, dtype=float))
              for t, (s, v) in raw.items()}
    stamps_s = {t: (np.asarray(s, dtype=np.int64) - t0) * 1e-9 for t, s in headers.items()}
    return Signals(name or bag_dir.name, int(t0), series, tuple(mismatches), stamps_s)


def _full_name(topic: str, namespace: str) -> str:
    """Return the recorded name of a topic relative to `namespace` ('/<ns>/<topic>')."""
    return '/' + '/'.join(p for p in (namespace.strip('/'), topic.strip('/')) if p)


def _header_stamp_ns(store, bag_dir, msg) -> int:
    """Return the header stamp [ns] of a message whose first field is a std_msgs/Header."""
    try:
        stamp = store.deserialize_cdr(msg.data, full_type_name(msg.msgtype)).header.stamp
    except Exception as exc:  # noqa: BLE001 - damaged bytes: say which message
        raise BagError(f'{bag_dir}: cannot decode the {msg.msgtype} message on '
                       f'{msg.topic} at {msg.timestamp_ns} ns ({exc})') from exc
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def held(signals: Signals, topic: str, at_s, before=math.nan):
    """Zero-order hold of `topic` at times at_s: its last value at or before each time."""
    t, v = signals.get(topic)
    at_s = np.asarray(at_s, dtype=float)
    if t.size == 0:
        return np.full(at_s.shape, math.nan)
    idx = np.searchsorted(t, at_s, side='right') - 1
    out = np.where(idx >= 0, v[np.clip(idx, 0, None)], before)
    return out.astype(float)


_NUMBER = re.compile(r'[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?')


def csv_cell(text: str) -> str:
    """Return a cell a spreadsheet shows as text.

    A cell that would start a formula (=, +, -, @, tab, CR; OWASP's list) and is not a
    plain number gets a leading apostrophe.
    """
    text = str(text)
    if text[:1] in ('=', '+', '-', '@', '\t', '\r') and not _NUMBER.fullmatch(text):
        return "'" + text
    return text


def export_csv(signals: Signals, path) -> Path:
    """One row per message time: time_s, then every topic held at that time.

    Topics that have not published yet at a row are empty cells. Columns are
    sorted by topic name.
    """
    path = Path(path)
    topics = sorted(signals.series)
    times = np.unique(np.concatenate([signals.series[t][0] for t in topics]))
    columns = [held(signals, t, times) for t in topics]
    try:
        with path.open('w', newline='') as stream:
            writer = csv.writer(stream)
            writer.writerow(['time_s'] + [csv_cell(t) for t in topics])
            for i, time_s in enumerate(times):
                writer.writerow([f'{time_s:.9f}'] + [
                    '' if math.isnan(c[i]) else csv_cell(repr(float(c[i]))) for c in columns])
    except OSError as exc:
        raise BagError(f'cannot write {path}: {exc.strerror or exc}') from exc
    return path
