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

"""`export`: number topics of a bag as CSV (pure, bags written here)."""

import csv

import numpy as np
import pytest

from actuator_bags.bag_export import NothingToExport, export_csv, held, load_signals
from actuator_bags.export import main as export_main

T0_NS = 1_700_000_000_000_000_000


def test_csv_has_a_row_per_message_time_and_held_values(tmp_path, float_bag):
    # /a and /b: 5 messages 0.1 s apart, /b 1 ns after /a; time 0 at the first /b
    float_bag(tmp_path / 'bag', np.full(4, 0.1), topics=('/a', '/b'), storage='sqlite3')
    assert export_main([str(tmp_path / 'bag'), '--out', str(tmp_path / 'x.csv'),
                        '--t0-topic', '/nope', 'b']) == 0
    with (tmp_path / 'x.csv').open() as stream:
        rows = list(csv.DictReader(stream))
    assert list(rows[0]) == ['time_s', 'a', 'b'] and len(rows) == 10
    assert rows[0] == {'time_s': '-0.000000001', 'a': '0.0', 'b': ''}
    assert rows[1] == {'time_s': '0.000000000', 'a': '0.0', 'b': '0.0'}
    assert rows[-1]['time_s'] == '0.400000000' and rows[-1]['b'] == '4.0'


def test_topic_choice_and_hold(tmp_path, float_bag):
    float_bag(tmp_path / 'bag', np.full(2, 0.5), topics=('/a', '/b'))
    signals = load_signals(tmp_path / 'bag', topics=['a'])
    assert list(signals.series) == ['a'] and signals.t0_ns == T0_NS and not signals.warnings
    np.testing.assert_allclose(held(signals, 'a', [-1.0, 0.0, 0.7, 5.0]),
                               [np.nan, 0.0, 1.0, 2.0])
    path = export_csv(signals, tmp_path / 'a.csv')
    assert path.read_text().splitlines()[1] == '0.000000000,0.0'


def test_nothing_to_export_and_unwritable_output_are_one_line(tmp_path, float_bag, capsys):
    float_bag(tmp_path / 'bag', np.full(2, 0.5), types={'/a': 'std_msgs/msg/String'})
    with pytest.raises(NothingToExport, match=r'has no topic to export .* it has: /a '
                                              r'\(std_msgs/msg/String\)'):
        load_signals(tmp_path / 'bag')
    float_bag(tmp_path / 'ok', np.full(2, 0.5))
    assert export_main([str(tmp_path / 'ok'), '--out', str(tmp_path / 'no' / 'x.csv')]) == 1
    err = capsys.readouterr().err
    assert err.startswith('export: cannot write ') and err.count('\n') == 1


def test_a_count_that_disagrees_with_the_metadata_is_reported(tmp_path, float_bag, capsys):
    float_bag(tmp_path / 'bag', np.full(2, 0.5))
    path = tmp_path / 'bag' / 'metadata.yaml'
    path.write_text(path.read_text().replace('    message_count: 3\n', '    message_count: 5\n'))
    assert export_main([str(tmp_path / 'bag'), '--out', str(tmp_path / 'x.csv')]) == 0
    assert 'export: WARNING /a: read 3 messages, metadata.yaml says 5' in capsys.readouterr().err
