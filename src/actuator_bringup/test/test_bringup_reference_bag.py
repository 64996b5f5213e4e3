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

"""Offline regression on the committed reference recording bags/reference_paper/."""

import json
import pathlib

import numpy as np
import pytest

from actuator_bags.bag_format import read_metadata
from actuator_bags.bag_reader import bag_summary

from actuator_bringup import analysis

BAG = pathlib.Path(__file__).resolve().parents[3] / 'bags' / 'reference_paper'


def test_reference_bag_is_small_and_complete():
    summary = bag_summary(BAG)
    assert summary.storage == 'mcap' and summary.version == 9
    assert sum(p.stat().st_size for p in BAG.rglob('*') if p.is_file()) < 5e6
    counts = {t.name: t.count for t in summary.topics}
    assert counts['/camera/image_raw'] >= 1
    assert min(counts[t] for t in ('/actuator/angle', '/actuator/pressure_cmd',
                                   '/plant/angle_true', '/plant/pressure')) >= 55
    meta = read_metadata(BAG)
    assert sum(f['message_count'] for f in meta['files']) == meta['message_count']


def test_reference_bag_reads_the_same_with_the_mcap_library():
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    angles = []
    with open(BAG / read_metadata(BAG)['relative_file_paths'][0], 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for _s, _channel, _m, msg in reader.iter_decoded_messages(topics=['/plant/angle_true'],
                                                                 log_time_order=True):
            angles.append(msg.data)
    signals = analysis.load_signals(BAG)
    np.testing.assert_array_equal(angles, signals.get('plant/angle_true')[1])


def test_frame_stamps_of_the_one_pass_are_the_mcap_library_headers():
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    stamps_ns = []
    with open(BAG / read_metadata(BAG)['relative_file_paths'][0], 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for _s, _channel, _m, msg in reader.iter_decoded_messages(topics=['/camera/image_raw'],
                                                                 log_time_order=True):
            stamps_ns.append(msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec)
    signals = analysis.load_signals(BAG)
    assert stamps_ns
    np.testing.assert_array_equal(analysis.image_stamps_s(signals),
                                  (np.asarray(stamps_ns, dtype=np.int64) - signals.t0_ns) * 1e-9)


def test_metrics_recomputed_from_the_bag_equal_the_recorded_ones():
    recorded = json.loads((BAG / 'metrics.json').read_text())['paper']
    metrics = analysis.metrics_dict(analysis.run_metrics(analysis.load_signals(BAG)))
    assert metrics                       # the runner also records notes (mode, signals, ...)
    for name, value in metrics.items():
        assert recorded[name] == pytest.approx(value, rel=1e-9, abs=1e-12), name
    # and the run did what the main job must show: it tracks 3.0 rad
    assert recorded['steady_state_error_rad'] < 0.03
    assert recorded['overshoot_fraction'] < 0.05


def test_metadata_keeps_each_hash_on_its_key_line():
    """rosbag2 writes `type_description_hash: RIHS01_...` on one line; so do we."""
    lines = (BAG / 'metadata.yaml').read_text().splitlines()
    hashes = [line for line in lines if 'type_description_hash' in line]
    assert hashes and all('RIHS01_' in line for line in hashes)
