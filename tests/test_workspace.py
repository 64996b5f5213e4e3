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

"""Check the workspace: every package is a real ament_python package.

Every executable resolves and runs the way `ros2 run` would start it.
"""

import ast
import configparser
import functools
import json
import os
import pathlib
import re
import subprocess
import sys

import pytest
from catkin_pkg.package import parse_package

WORKSPACE = pathlib.Path(__file__).resolve().parents[1]
PACKAGE_DIRS = sorted(p.parent for p in (WORKSPACE / 'src').glob('*/package.xml'))
PACKAGE_NAMES = [p.name for p in PACKAGE_DIRS]
REQUIRED = {'actuator_model', 'angle_estimator', 'operator_controller', 'plant_sim'}
# Import names of everything outside the standard library and the workspace ->
# the rosdep key that provides it (rosdistro's rosdep/base.yaml and python.yaml,
# or a ROS package name). `rosdep install --from-paths src` installs exactly these.
THIRD_PARTY = {
    'numpy': 'python3-numpy', 'scipy': 'python3-scipy', 'yaml': 'python3-yaml',
    'cv2': 'python3-opencv', 'matplotlib': 'python3-matplotlib',
    'rosbags': 'python3-rosbags-pip', 'ruamel': 'python3-ruamel.yaml',
    'serial': 'python3-serial', 'pytest': 'python3-pytest',
    # No key for the `mcap` reader alone; mcap-ros2-support (pip) depends on it.
    'mcap': 'mcap-ros2-support', 'mcap_ros2': 'mcap-ros2-support',
    # No rosdep key for python zstandard (rosdistro rosdep/*.yaml); the `mcap` reader
    # requires it (zstd chunks), so mcap-ros2-support (pip) installs it.
    'zstandard': 'mcap-ros2-support',
    'rclpy': 'rclpy', 'rcl_interfaces': 'rcl_interfaces',
    'ament_index_python': 'ament_index_python', 'launch': 'launch', 'launch_ros': 'launch_ros',
    'std_msgs': 'std_msgs', 'sensor_msgs': 'sensor_msgs',
    'builtin_interfaces': 'builtin_interfaces',
    'diagnostic_msgs': 'diagnostic_msgs', 'rosgraph_msgs': 'rosgraph_msgs',
    'test_msgs': 'test_msgs', 'std_srvs': 'std_srvs', 'geometry_msgs': 'geometry_msgs',
    'catkin_pkg': 'python3-catkin-pkg',
}
# Imported only by the workspace-level tests in tests/ (no package manifest declares them):
# python-control has no rosdep key.
WORKSPACE_TEST_ONLY = {'control'}
# The workspace's test support (tests/testkit.py, on sys.path through the top conftest.py):
# package tests import it, as they use that conftest's fixtures; no package provides it.
WORKSPACE_TEST_SUPPORT = {'testkit'}
# The library of the tree beside the packages (benchmarks/benchlib): its simulated hosts serve
# the cross-host tests and benchmarks alike; tests may import it, it imports no test code.
BENCHMARK_LIBRARY = {'benchlib'}


def _setup_call(pkg_dir):
    tree = ast.parse((pkg_dir / 'setup.py').read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and getattr(node.func, 'id', '') == 'setup':
            return node
    raise AssertionError(f'{pkg_dir}/setup.py has no setup() call')


def _setup_keyword(pkg_dir, name):
    constants = {}
    tree = ast.parse((pkg_dir / 'setup.py').read_text())
    for node in tree.body:
        if isinstance(node, ast.Assign) and isinstance(node.value, ast.Constant):
            constants[node.targets[0].id] = node.value.value
    for keyword in _setup_call(pkg_dir).keywords:
        if keyword.arg == name:
            if isinstance(keyword.value, ast.Name):
                return constants[keyword.value.id]
            return ast.literal_eval(keyword.value)
    return None


def console_scripts(pkg_dir):
    entry_points = _setup_keyword(pkg_dir, 'entry_points') or {}
    scripts = []
    for line in entry_points.get('console_scripts', []):
        name, target = (part.strip() for part in line.split('='))
        scripts.append((name, target))
    return scripts


def test_required_packages_present():
    assert REQUIRED <= set(PACKAGE_NAMES)
    assert (WORKSPACE / 'colcon.meta').is_file() and (WORKSPACE / 'bags').is_dir()


@pytest.mark.parametrize('pkg_dir', PACKAGE_DIRS, ids=PACKAGE_NAMES)
def test_package_is_ament_python_and_consistent(pkg_dir):
    package = parse_package(str(pkg_dir / 'package.xml'))  # catkin_pkg validates, as colcon does
    assert package.package_format == 3
    assert package.name == pkg_dir.name
    assert package.get_build_type() == 'ament_python'
    assert _setup_keyword(pkg_dir, 'name') == package.name
    assert _setup_keyword(pkg_dir, 'version') == package.version, 'setup.py vs package.xml'
    assert (pkg_dir / 'resource' / package.name).is_file()
    assert (pkg_dir / package.name / '__init__.py').is_file()
    cfg = configparser.ConfigParser()
    cfg.read(pkg_dir / 'setup.cfg')
    assert cfg['develop']['script_dir'] == f'$base/lib/{package.name}'
    assert cfg['install']['install_scripts'] == f'$base/lib/{package.name}'


@functools.lru_cache(maxsize=None)
def _import_nodes(path) -> tuple:
    """Return the import statements of a file, anywhere in it (parsed once per session)."""
    return tuple(node for node in ast.walk(ast.parse(path.read_text(), str(path)))
                 if isinstance(node, (ast.Import, ast.ImportFrom)))


def _imported_top_levels(paths):
    names = set()
    for path in paths:
        for node in _import_nodes(path):
            if isinstance(node, ast.Import):
                names.update(alias.name.split('.')[0] for alias in node.names)
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names.add(node.module.split('.')[0])
    return names


@pytest.mark.parametrize('pkg_dir', PACKAGE_DIRS, ids=PACKAGE_NAMES)
def test_declared_dependencies_cover_imports(pkg_dir):
    """What the code imports from the workspace, ROS or pip is declared in package.xml.

    With its rosdep key, so `rosdep install --from-paths src` leaves nothing missing.
    """
    package = parse_package(str(pkg_dir / 'package.xml'))
    run_deps = {d.name for d in package.exec_depends + package.build_export_depends}
    test_deps = run_deps | {d.name for d in package.test_depends}
    code = (sorted((pkg_dir / package.name).rglob('*.py'))
            + sorted((pkg_dir / 'launch').glob('*.py')))
    tests = sorted((pkg_dir / 'test').rglob('*.py'))
    for files, declared, kind in ((code, run_deps, 'exec_depend'),
                                  (tests, test_deps, 'test_depend or exec_depend')):
        for name in sorted(_imported_top_levels(files)):
            if name in sys.stdlib_module_names or name == package.name:
                continue
            if files is tests and name in WORKSPACE_TEST_SUPPORT:
                continue
            key = name if name in PACKAGE_NAMES else THIRD_PARTY.get(name)
            assert key is not None, (
                f'{package.name} imports {name}, which has no rosdep key in THIRD_PARTY: add it '
                '(rosdistro rosdep/*.yaml) or do not import it')
            assert key in declared, f'{package.name} imports {name}: needs <{kind}>{key}'


def test_workspace_tests_import_only_declared_or_workspace_only_modules():
    files = sorted((WORKSPACE / 'tests').glob('*.py')) + [WORKSPACE / 'conftest.py']
    local = {path.stem for path in files}      # helper modules beside the tests
    allowed = (set(PACKAGE_NAMES) | set(THIRD_PARTY) | WORKSPACE_TEST_ONLY | BENCHMARK_LIBRARY
               | local)
    unknown = {name for name in _imported_top_levels(files)
               if name not in sys.stdlib_module_names and name not in allowed}
    assert not unknown, f'tests/ imports {sorted(unknown)}: list them in THIRD_PARTY'


def test_actuator_model_is_pure():
    files = sorted((WORKSPACE / 'src' / 'actuator_model' / 'actuator_model').rglob('*.py'))
    assert 'rclpy' not in _imported_top_levels(files)


def test_colcon_meta_names_every_workspace_package():
    """`colcon test` passes each package the same pytest arguments (importlib mode)."""
    meta = json.loads((WORKSPACE / 'colcon.meta').read_text())
    assert set(meta['names']) == set(PACKAGE_NAMES)


def test_ci_runs_the_readme_test_command():
    readme = (WORKSPACE / 'README.md').read_text()
    ci = (WORKSPACE / '.ci' / 'run').read_text()
    assert 'bash scripts/test.sh' in readme and 'bash scripts/test.sh' in ci
    assert 'bash scripts/run_experiment.sh' in readme


# --- after the build: what `ros2 run` sees ------------------------------------

ALL_SCRIPTS = [(p.name, name, target) for p in PACKAGE_DIRS for name, target in console_scripts(p)]


def test_workspace_is_built_and_sourced():
    prefixes = os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep)
    for name in PACKAGE_NAMES:
        assert any(pathlib.Path(p).name == name and 'install' in p for p in prefixes), (
            f'{name} is not on AMENT_PREFIX_PATH: run through scripts/test.sh')


@pytest.mark.parametrize('pkg_dir', PACKAGE_DIRS, ids=PACKAGE_NAMES)
def test_share_files_installed(pkg_dir):
    from ament_index_python.packages import get_package_share_directory
    share = pathlib.Path(get_package_share_directory(pkg_dir.name))
    assert (share / 'package.xml').is_file()
    for config in (pkg_dir / 'config').glob('*.yaml'):
        assert (share / 'config' / config.name).is_file(), f'{config.name} not installed'


@pytest.fixture(scope='module')
def help_runs():
    """Run `<executable> --help` of every console script, four at a time.

    Each is an interpreter importing its package: side by side they take a fraction of the
    time. (package, executable) -> (path, future of its CompletedProcess).
    """
    import concurrent.futures

    from actuator_ros_utils.executables import resolve_executable

    def run(path):
        return subprocess.run([path, '--help'], capture_output=True, text=True, timeout=120,
                              stdin=subprocess.DEVNULL)
    with concurrent.futures.ThreadPoolExecutor(max_workers=4) as pool:
        runs = {}
        for package, executable, _ in ALL_SCRIPTS:
            path = resolve_executable(package, executable)
            runs[(package, executable)] = (path, pool.submit(run, path))
        concurrent.futures.wait([future for _, future in runs.values()])
    return runs


@pytest.mark.process
@pytest.mark.parametrize('package, executable, target', ALL_SCRIPTS,
                         ids=[f'{p}/{e}' for p, e, _ in ALL_SCRIPTS])
def test_executable_resolves_and_answers_help(help_runs, package, executable, target):
    path, future = help_runs[(package, executable)]
    assert path.endswith(os.path.join('lib', package, executable)) and os.access(path, os.X_OK)
    result = future.result()
    assert result.returncode == 0, result.stderr[-2000:]
    assert re.search(r'usage', result.stdout + result.stderr, re.IGNORECASE)


def test_missing_executable_is_a_clear_error():
    from actuator_ros_utils.executables import ExecutableNotFoundError, resolve_executable
    with pytest.raises(ExecutableNotFoundError, match='no executable'):
        resolve_executable('plant_sim', 'does_not_exist')
    with pytest.raises(ExecutableNotFoundError, match='not in the ament index'):
        resolve_executable('no_such_package', 'x')


@pytest.mark.process
def test_ros2_run_script_execs_like_ros2_run():
    result = subprocess.run([str(WORKSPACE / 'scripts' / 'ros2_run'), 'actuator_model',
                             'fit_model', '--help'], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0 and 'usage' in result.stdout.lower(), result.stderr
    missing = subprocess.run([str(WORKSPACE / 'scripts' / 'ros2_run'), 'plant_sim', 'nope'],
                             capture_output=True, text=True, timeout=60)
    assert missing.returncode == 1 and 'no executable' in missing.stderr



def test_code_passes_the_ament_lint_rules():
    """Pass pyflakes, pycodestyle at 99 columns and pep257 as ament_flake8/ament_pep257 do.

    Configured once in ruff.toml (ruff is pinned).
    """
    result = subprocess.run(['ruff', 'check', '--no-cache', 'src', 'tests', 'benchmarks',
                             'conftest.py'], cwd=WORKSPACE, capture_output=True, text=True,
                            timeout=120)
    assert result.returncode == 0, result.stdout[-4000:]


#: The Apache-2.0 header every package.xml's license asks for, in the form ament_copyright
#: recognises (its apache2 file header template; an SPDX line alone it does not identify).
LICENSE_HEADER = """# Copyright 2026 The actuator project authors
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
"""
LICENSED = sorted(str(p.relative_to(WORKSPACE)) for tree in ('src', 'tests', 'benchmarks')
                  for p in (WORKSPACE / tree).rglob('*.py'))


@pytest.mark.parametrize('path', LICENSED)
def test_every_python_file_has_the_license_header(path):
    lines = (WORKSPACE / path).read_text().splitlines(keepends=True)
    while lines and lines[0].startswith('#!'):
        lines.pop(0)
    assert ''.join(lines).startswith(LICENSE_HEADER), f'{path}: no Apache-2.0 header first'



# -- the import graph ------------------------------------------------------------------------
def _python_roots():
    """Return (import root, files, is test code) for every tree of the workspace's Python."""
    roots = [(pkg_dir, sorted((pkg_dir / pkg_dir.name).rglob('*.py')), False)
             for pkg_dir in PACKAGE_DIRS]
    roots += [(pkg_dir / 'launch', sorted((pkg_dir / 'launch').glob('*.py')), False)
              for pkg_dir in PACKAGE_DIRS]
    roots += [(pkg_dir, [pkg_dir / 'setup.py'], False) for pkg_dir in PACKAGE_DIRS]
    roots.append((WORKSPACE / 'benchmarks', sorted((WORKSPACE / 'benchmarks').rglob('*.py')),
                  False))
    roots += [(pkg_dir / 'test', sorted((pkg_dir / 'test').rglob('*.py')), True)
              for pkg_dir in PACKAGE_DIRS]
    roots.append((WORKSPACE / 'tests', sorted((WORKSPACE / 'tests').glob('*.py')), True))
    roots.append((WORKSPACE, [WORKSPACE / 'conftest.py'], True))
    return roots


def _module_name(root, path) -> str:
    parts = list(path.relative_to(root).with_suffix('').parts)
    return '.'.join(parts[:-1] if parts[-1] == '__init__' else parts)


def _imports(path, module: str) -> set:
    """Return the modules `path` (module `module`) imports, anywhere in the file.

    `from a import b` names a.b when b is a module, else a; relative imports are resolved
    against `module`.
    """
    is_package = path.name == '__init__.py'
    names = set()
    for node in _import_nodes(path):
        if isinstance(node, ast.Import):
            names.update((alias.name, None) for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ''
            if node.level:
                package = module.split('.') if is_package else module.split('.')[:-1]
                package = package[:len(package) - (node.level - 1)]
                base = '.'.join(p for p in (*package, base) if p)
            names.update((base, alias.name) for alias in node.names)
    return names


@functools.lru_cache(maxsize=1)
def _import_graph():
    """Return {(root, module): set of imported (root, module)}, test code, and the file map.

    Modules are keyed by their tree as well as their name: the package test folders each
    have a `conftest`, and a name resolves to the module of the first tree that has it
    (package code, then benchmarks, then the test trees). Read once for the tests that use it
    (they only read it).
    """
    modules, files, test_code = {}, {}, set()
    for root, paths, is_test in _python_roots():
        for path in paths:
            key = (root, _module_name(root, path))
            files[key] = path
            if is_test:
                test_code.add(key)
            modules.setdefault(key[1], []).append(key)

    def resolve(importer, name):
        same_tree = (importer[0], name)
        if same_tree in files:
            return same_tree
        found = modules.get(name)
        return found[0] if found else None

    graph = {}
    for key, path in files.items():
        edges = set()
        for base, member in _imports(path, key[1]):
            target = (resolve(key, f'{base}.{member}') if member and member != '*' else None) \
                or resolve(key, base)
            if target is not None and target != key:
                edges.add(target)
        graph[key] = edges
    return graph, test_code, files


def _cycles(graph) -> list:
    """Return the strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on_stack, found = {}, {}, [], set(), []

    def visit(node):
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for nxt in graph.get(node, ()):
            if nxt not in index:
                visit(nxt)
                low[node] = min(low[node], low[nxt])
            elif nxt in on_stack:
                low[node] = min(low[node], index[nxt])
        if low[node] == index[node]:
            component = []
            while True:
                top = stack.pop()
                on_stack.discard(top)
                component.append(top)
                if top == node:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return found


def test_no_import_circle_anywhere():
    """No module reaches itself through imports, lazy (function-level) ones included."""
    graph, _test_code, _files = _import_graph()
    assert sum(len(edges) for edges in graph.values()) > 100      # the graph was read
    circles = [' -> '.join(name for _root, name in component)
               for component in _cycles(graph)]
    assert not circles, 'import circles: ' + '; '.join(circles)


def test_the_import_circle_check_finds_a_circle():
    a, b, c = (WORKSPACE, 'a'), (WORKSPACE, 'b'), (WORKSPACE, 'c')
    assert _cycles({a: {b}, b: {c}, c: {a}}) == [[a, b, c]]
    assert _cycles({a: {b}, b: {c}, c: set()}) == []


def test_nothing_outside_the_test_trees_imports_test_code():
    """Package code, launch files, setup.py and benchmarks import no test code.

    Test code: the modules of tests/ and of the package test folders (testkit, the fault
    graphs, conftest, ...).
    """
    graph, test_code, files = _import_graph()
    assert test_code and any('testkit' == name for _root, name in test_code)
    wrong = [f'{files[key].relative_to(WORKSPACE)} imports '
             f'{files[target].relative_to(WORKSPACE)}'
             for key, edges in sorted(graph.items()) if key not in test_code
             for target in sorted(edges) if target in test_code]
    assert not wrong, '; '.join(wrong)


#: Files whose docstrings are reworded in other branches; ruff.toml switches D205 and D401
#: on for everything once they are merged (then this test and the list go).
#: What an issue-tracker reference looks like (the word, then a number): none in the code.
ISSUE_REFERENCE = re.compile(r'\bissues?\s+#?\d+', re.IGNORECASE)
CODE_SUFFIXES = ('.py', '.yaml', '.yml', '.xml', '.cfg', '.sh', '.ini', '.toml', '.json')


def _code_files():
    for top in ('src', 'tests', 'benchmarks', 'scripts', '.ci'):
        for path in sorted((WORKSPACE / top).rglob('*')):
            if path.is_file() and (path.suffix in CODE_SUFFIXES or top in ('scripts', '.ci')):
                yield path
    for name in ('conftest.py', 'pytest.ini', 'ruff.toml', 'colcon.meta'):
        yield WORKSPACE / name


def test_no_code_refers_to_an_issue_number():
    """Check that code states its contract, not the tracker's history (no "issue N")."""
    found = [f'{path.relative_to(WORKSPACE)}:{number}: {line.strip()}'
             for path in _code_files() if path.exists()
             for number, line in enumerate(path.read_text(errors='replace').split('\n'), 1)
             if ISSUE_REFERENCE.search(line)]
    assert not found, '\n'.join(found[:20])


def test_the_issue_reference_pattern_finds_references():
    number = '12'   # not written next to the word, or this file would match
    assert ISSUE_REFERENCE.search(f'# as issue {number} asked')
    assert ISSUE_REFERENCE.search(f'Issues #{number}')
    assert not ISSUE_REFERENCE.search('the issue of a 12 V supply')
