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

"""Check the tree beside the packages: benchmarks/, its library benchlib, the figures.

It imports nothing from tests/, has no import circle, and its tools run.
"""

import ast
import importlib.util
import pathlib
import subprocess
import sys

import pytest

WORKSPACE = pathlib.Path(__file__).resolve().parents[1]
BENCHMARKS = WORKSPACE / 'benchmarks'
TREE = sorted(BENCHMARKS.rglob('*.py'))
TEST_MODULES = {p.stem for p in (WORKSPACE / 'tests').glob('*.py')}


def _module_name(path: pathlib.Path) -> str:
    """Import name of a file of the tree as its scripts see it (benchmarks/ on sys.path)."""
    parts = path.relative_to(BENCHMARKS).with_suffix('').parts
    return '.'.join(parts[:-1] if parts[-1] == '__init__' else parts)


def _imports(path: pathlib.Path) -> set:
    """Every module name an import statement of the file names, at any depth."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module)
            names.update(f'{node.module}.{alias.name}' for alias in node.names)
    return names


@pytest.mark.parametrize('path', TREE, ids=[str(p.relative_to(BENCHMARKS)) for p in TREE])
def test_the_tree_imports_nothing_from_tests(path):
    top_levels = {name.split('.')[0] for name in _imports(path)}
    assert not top_levels & TEST_MODULES, f'{path.name} imports test code'
    assert "'tests'" not in path.read_text(), f'{path.name} puts tests/ on sys.path'


def test_the_tree_has_no_import_circle():
    modules = {_module_name(p): p for p in TREE}
    graph = {name: {m for m in _imports(path) if m in modules and m != name}
             for name, path in modules.items()}
    for name in graph:   # a package's modules import it as their parent: not a circle
        graph[name] = {m for m in graph[name] if not name.startswith(m + '.')}

    def reach(start):
        seen, todo = set(), list(graph[start])
        while todo:
            name = todo.pop()
            if name not in seen:
                seen.add(name)
                todo.extend(graph[name])
        return seen
    circles = sorted(name for name in graph if name in reach(name))
    assert not circles, f'import circle through {circles}'


def _load(path: pathlib.Path):
    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


MODEL_FIGURES = BENCHMARKS / 'figures' / 'model_figures.py'


def test_every_parameter_the_tuner_searches_is_one_the_controller_has():
    """A search space naming a removed parameter, or bounds it refuses, stops the tuner."""
    from dataclasses import fields

    from operator_controller import ControllerParameters
    tune = _load(BENCHMARKS / 'tune_robust.py')
    names = {f.name for f in fields(ControllerParameters)}
    for mode, space in tune.SPACES.items():
        base = ControllerParameters(mode=mode) if mode != 'operator' else ControllerParameters()
        for name, low, high, step, _integer in space:
            assert name in names, (mode, name)
            assert low <= getattr(base, name) <= high and step > 0, (mode, name)
            for bound in (low, high):      # the search reaches its bounds
                base.replace(**{name: bound})


def test_model_figures_writes_pngs(tmp_path, capsys):
    model_figures = _load(MODEL_FIGURES)
    assert model_figures.main(['--out', str(tmp_path / 'figs'), '--table']) == 0
    for name in model_figures.FIGURE_FILES:
        data = (tmp_path / 'figs' / name).read_bytes()
        assert data[:8] == b'\x89PNG\r\n\x1a\n' and len(data) > 10_000
    assert '| p [Pa] |' in capsys.readouterr().out
    assert model_figures.main(['--out', str(tmp_path), '--dead-zone-pa', '-1']) == 1


@pytest.mark.process
def test_model_figures_runs_as_a_program():
    result = subprocess.run([sys.executable, str(MODEL_FIGURES), '--help'], capture_output=True,
                            text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert 'usage: model_figures' in result.stdout


@pytest.fixture
def benchlib_on_path(monkeypatch):
    monkeypatch.syspath_prepend(str(BENCHMARKS))
    from benchlib import dds
    return dds


@pytest.mark.process
def test_image_transport_roles_between_two_processes(benchlib_on_path):
    """bench_bringup's publisher and subscriber (benchlib.image_hop) over reliable QoS."""
    bench_bringup = _load(BENCHMARKS / 'bench_bringup.py')
    median_ms, loss = bench_bringup.measure_transport(True, 'reliable', count=20, rate_hz=30.0)
    assert loss == 0.0
    assert 0.0 < median_ms < 1000.0


@pytest.mark.process
def test_jpeg_hop_roles_between_two_processes(benchlib_on_path):
    """bench_cross_host's hop roles on one host: every JPEG frame decoded at the far end."""
    dds = benchlib_on_path
    env = dds.dds_env(True)
    script = str(BENCHMARKS / 'bench_cross_host.py')

    def role(*args):
        return subprocess.Popen([sys.executable, script, '--role', *map(str, args)], env=env,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    sub = role('hop_sub', 'jpeg', 10, 60)
    pub = role('hop_pub', 'jpeg', 95, 10, 10.0, 30)
    sent = dds.json_out(pub, 90)
    latencies = dds.json_out(sub, 60)['latencies_ms']
    assert sent['published'] == 10 and 1_000 < sent['bytes'] < 640 * 480 * 3
    assert len(latencies) == 10 and all(lat > 0.0 for lat in latencies)


def _run_all(benchlib_on_path):
    return _load(BENCHMARKS / 'run_all.py')


def test_run_all_only_replaces_the_sections_it_ran(benchlib_on_path, tmp_path):
    run_all = _run_all(benchlib_on_path)
    from benchlib import Report
    path = tmp_path / 'BENCHMARKS.md'
    path.write_text('# Benchmarks\n\n- Date: 2026-01-02 03:04 UTC\n- Machine: old\n\n'
                    '## kept\n\n| metric |\n|---|\n| old kept row |\n\n'
                    '## rerun\n\n| metric |\n|---|\n| old rerun row |\n', encoding='utf-8')
    report = Report()
    report.add('rerun', 'new figure', 2.0, 's', baseline='base', baseline_value=4.0)
    report.add('added', 'other figure', 1.0, 'ms', note='a note')
    report.text('added', '| a | b |\n|---|---|\n| 1 | 2 |')
    run_all.write_markdown(report, path, [], keep_others=True)
    text = path.read_text(encoding='utf-8')
    names = [line[3:] for line in text.split('\n') if line.startswith('## ')]
    assert names == ['kept', 'rerun', 'added']
    kept = text[text.index('## kept'):text.index('## rerun')]
    assert 'Measured 2026-01-02 03:04 UTC on old.' in kept and 'old kept row' in kept
    rerun = text[text.index('## rerun'):text.index('## added')]
    assert 'old rerun row' not in rerun and '| new figure | 2 s | base: 4 s | 0.5 |' in rerun
    assert 'Measured 2026-01-02' not in rerun and 'Measured ' in rerun
    added = text[text.index('## added'):]
    assert '- a note' in added and '| 1 | 2 |' in added
    assert '- Date:' not in text and '- Machine:' not in text
    assert f'UTC on {run_all._machine()}.' in rerun
    # written again from the same run, the file does not change (the dates stay per section)
    run_all.write_markdown(Report(), path, [], keep_others=True)
    assert path.read_text(encoding='utf-8').split('## ', 1)[1] == text.split('## ', 1)[1]


def test_run_all_without_only_writes_this_run_alone(benchlib_on_path, tmp_path):
    run_all = _run_all(benchlib_on_path)
    from benchlib import Report
    path = tmp_path / 'BENCHMARKS.md'
    path.write_text('# Benchmarks\n\n## stale\n\nold\n', encoding='utf-8')
    report = Report()
    report.add('fresh', 'figure', 1.0, 's')
    run_all.write_markdown(report, path, [('broken', 'ValueError: x')])
    text = path.read_text(encoding='utf-8')
    assert '## stale' not in text and '## fresh' in text
    assert '## Failed benchmarks' in text and '`broken`: ValueError: x' in text
