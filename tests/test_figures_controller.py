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

"""The controller's figure and report generators of benchmarks/figures/, run on small inputs."""

import importlib.util
import pathlib
import subprocess
import sys

import pytest

FIGURES = pathlib.Path(__file__).resolve().parents[1] / 'benchmarks' / 'figures'
PNG = b'\x89PNG\r\n\x1a\n'


def _load(name: str):
    path = FIGURES / f'{name}.py'
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_controller_report_prints_the_tables_and_writes_the_staircase(tmp_path, capsys):
    report = _load('controller_report')
    assert report.main(['--out', str(tmp_path), '--rates', '10', '--factors', '1.0',
                        '--dwell', '1.5']) == 0
    out = capsys.readouterr().out
    assert (tmp_path / 'staircase_10hz.png').read_bytes()[:8] == PNG
    for title in report.study.CASE_TITLES.values():
        assert f'### {title}, 10 Hz' in out
    assert report.DEFINITIONS in out and '1.5 s per level' in out
    # One summary row per controller, each judged against the rig's acceptance.
    rows = [line for line in out.splitlines() if line.startswith('| ') and '| 10 | x1.0 |' in line]
    assert [row.split(' | ')[0][2:] for row in rows] == list(report.study.CASES)
    assert all('(' in row and '<= 1 s) |' in row for row in rows)
    sweep = [line for line in out.splitlines() if line.startswith('| ') and '| x1.0 |' in line
             and '| 10 |' not in line]
    assert len(sweep) == len(report.ROBUSTNESS)


def test_robust_stability_is_for_the_operators_that_ran(tmp_path, capsys):
    figure = _load('robust_stability')
    assert figure.main(['--out', str(tmp_path), '--e-points', '2', '--duration', '2']) == 0
    out = capsys.readouterr().out
    for name in figure.FIGURE_FILES:
        assert (tmp_path / name).read_bytes()[:8] == PNG
    def table(title):
        return out.split(title, 1)[1].split('\n\n')[1]
    default = table('eq. (15), default loop')
    rows = [line for line in default.splitlines() if line.startswith(('| eq.', '| exact'))]
    assert len(rows) == len(figure.truths())
    assert all(row.endswith('| 0 | 0 |') for row in rows)   # A = 0: Q identically 0
    paper = table('eq. (15), paper loop')
    assert '| eq. (10), true dead zone 0 kPa | unbounded |' in paper   # E x0.6 passes p_crit
    # A record gives a lower bound of the norm; no fixed verdict is printed.
    assert out.count('a lower bound of the norm over the pairs visited') == 6
    assert 'holds on this record' not in out
    assert figure.main(['--out', str(tmp_path), '--e-points', '1']) == 1


@pytest.mark.process
@pytest.mark.parametrize('name', ['controller_report', 'robust_stability'])
def test_figure_generators_run_as_programs(name):
    result = subprocess.run([sys.executable, str(FIGURES / f'{name}.py'), '--help'],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert f'usage: {name}' in result.stdout
