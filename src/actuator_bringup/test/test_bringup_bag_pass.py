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

"""One bag pass per analysed run: every file of the bag is opened once.

The opens are counted where any reader must go through (the `open` built-in,
`os.open` and sqlite3's connect), so a second pass through another reader
(bag_summary, decoded_messages, the mcap library) counts as well.
"""

import builtins
import collections
import io
import os
import pathlib
import shutil
import sqlite3

import pytest

from actuator_bags.bag_format import read_metadata
from actuator_bringup import analysis, run_report
from actuator_bringup.analyse import main as analyse_main
from actuator_bringup.graphs import SIM
from actuator_bringup.reference_plan import loop_parameters, plan_reference
from actuator_bringup.scenario import load_scenario

REFERENCE = pathlib.Path(__file__).resolve().parents[3] / 'bags' / 'reference_paper'


def copy_of_reference(directory: pathlib.Path, name: str) -> pathlib.Path:
    bag = directory / name
    bag.mkdir()
    for entry in ['metadata.yaml', *read_metadata(REFERENCE)['relative_file_paths']]:
        shutil.copy2(REFERENCE / entry, bag / entry)
    return bag


class OpenCounter:
    """Count the opens of each file of the bags watched: opens[(bag name, file name)]."""

    def __init__(self):
        self.files = {}          # bag directory -> the names of its files
        self.opens = collections.Counter()

    def watch(self, bag) -> set:
        """Start counting the files of `bag`; return their names (read before counting)."""
        bag = pathlib.Path(bag).resolve()
        self.files[bag] = {'metadata.yaml', *(pathlib.Path(p).name for p in
                                              read_metadata(bag)['relative_file_paths'])}
        return self.files[bag]

    def note(self, path) -> None:
        if isinstance(path, int):
            return
        path = pathlib.Path(os.fsdecode(path)).resolve()
        if path.name in self.files.get(path.parent, ()):
            self.opens[(path.parent.name, path.name)] += 1


@pytest.fixture
def counter(monkeypatch):
    counter = OpenCounter()

    def counting(real):
        def wrapper(file, *args, **kwargs):
            counter.note(file)
            return real(file, *args, **kwargs)
        return wrapper

    def counting_connect(real):
        def wrapper(database, *args, **kwargs):
            text = os.fsdecode(database)
            counter.note(text[len('file:'):].split('?')[0] if text.startswith('file:')
                         else text)
            return real(database, *args, **kwargs)
        return wrapper

    monkeypatch.setattr(builtins, 'open', counting(builtins.open))
    monkeypatch.setattr(io, 'open', counting(io.open))
    monkeypatch.setattr(os, 'open', counting(os.open))
    monkeypatch.setattr(sqlite3, 'connect', counting_connect(sqlite3.connect))
    return counter


def test_the_counter_sees_a_second_pass(tmp_path, counter):
    """The reader of `ros2 run actuator_bags info` is a pass of its own: counted."""
    from actuator_bags.bag_reader import bag_summary
    bag = copy_of_reference(tmp_path, 'run')
    files = counter.watch(bag)
    analysis.load_signals(bag)
    assert counter.opens == {(bag.name, f): 1 for f in files}
    bag_summary(bag)
    assert counter.opens == {(bag.name, f): 2 for f in files}


def test_analyse_run_and_the_experiment_report_read_the_bag_once(tmp_path, counter):
    scenario = load_scenario('paper')
    params = loop_parameters(scenario)
    plan = plan_reference(scenario, params)
    bag = copy_of_reference(tmp_path, scenario.name)
    files = counter.watch(bag)
    result = run_report.analyse_run(scenario, bag, mode=SIM, log=lambda _m: None, plan=plan,
                                    params=params)
    run_report.report([result], log=lambda _m: None)
    run_report.report_single(result, log=lambda _m: None)
    assert counter.opens == {(bag.name, f): 1 for f in files}
    # The one pass gave the timing its frame stamps (not the true-angle arrivals).
    assert result.timing.latency_source == 'image stamps'
    assert (bag / f'{scenario.name}.csv').is_file() and (bag / 'metrics.json').is_file()


def test_the_analyse_command_reads_each_bag_once(tmp_path, counter):
    bags = (copy_of_reference(tmp_path, 'a'), copy_of_reference(tmp_path, 'b'))
    want = {(b.name, f): 1 for b in bags for f in counter.watch(b)}
    code = analyse_main([str(bags[0]), '--out', str(tmp_path / 'a.csv'), '--metrics',
                         str(tmp_path / 'm.json'), '--plot', str(tmp_path / 'a.png'),
                         '--compare', str(bags[1])])
    assert code == 0
    assert counter.opens == want
