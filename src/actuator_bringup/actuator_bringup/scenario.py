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

"""Experiment scenarios: config/scenario_<name>.yaml -> what each process gets (no rclpy).

A scenario names the plant's TRUE parameters (plant_sim node parameters on
top of plant_sim's config/plant.yaml), the estimator's parameters (on top of
its own defaults), which controller parameter file of operator_controller's
config/ to load plus overrides (e.g. `mode: pi`), the reference, the
duration, what to record, and optionally scenarios to compare with and to
run after the comparison. See docs/experiments.md for the format.

The reference is one of three kinds (`Scenario.kind`):
- 'step': reference_rad from t = 0 for duration_s;
- 'ramp': from 0 to reference_rad in ramp_s, then held until duration_s;
- 'staircase': `staircase: {levels: [...], dwell_s: S}`, each level held
  dwell_s; a level `max` is the reachable maximum (reference_plan), and the
  duration is the number of levels times dwell_s.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from actuator_ros_utils.param_spec import is_real

PACKAGE = 'actuator_bringup'
_NAME = re.compile(r'^[A-Za-z0-9_]+$')


class ScenarioError(ValueError):
    """A scenario file is missing, malformed or names something that does not exist."""


@dataclass(frozen=True)
class Scenario:
    name: str
    description: str
    duration_s: float
    reference_rad: float
    plant: dict = field(default_factory=dict)
    estimator: dict = field(default_factory=dict)
    controller_config: str = ''
    controller: dict = field(default_factory=dict)
    record_images: bool = True
    image_decimation: int = 1
    compare_with: tuple = ()
    followed_by: tuple = ()
    path: str = ''
    ramp_s: float = 0.0
    #: Staircase levels [rad]; None stands for the reachable maximum ('max').
    levels: tuple = ()
    dwell_s: float = 0.0

    @property
    def kind(self) -> str:
        """'staircase', 'ramp' or 'step' (see the module docstring)."""
        return 'staircase' if self.levels else ('ramp' if self.ramp_s > 0.0 else 'step')

    def replace(self, **changes) -> 'Scenario':
        from dataclasses import replace
        return replace(self, **changes)


def config_dir() -> Path:
    """Return the installed config/ of this package (falls back to the source tree)."""
    try:
        from ament_index_python.packages import get_package_share_directory
        return Path(get_package_share_directory(PACKAGE)) / 'config'
    except (ImportError, LookupError):
        return Path(__file__).resolve().parent.parent / 'config'


def available_scenarios(directory: Path | None = None) -> list:
    directory = directory or config_dir()
    return sorted(p.stem[len('scenario_'):] for p in directory.glob('scenario_*.yaml'))


def scenario_path(name_or_path: str, directory: Path | None = None) -> Path:
    candidate = Path(name_or_path)
    if candidate.suffix in ('.yaml', '.yml') and candidate.is_file():
        return candidate
    directory = directory or config_dir()
    path = directory / f'scenario_{name_or_path}.yaml'
    if not path.is_file():
        raise ScenarioError(f"no scenario '{name_or_path}' ({path}); available: "
                            f'{", ".join(available_scenarios(directory)) or "none"}')
    return path


def _number(data, key, where, minimum=None):
    value = data.get(key)
    if not is_real(value):
        raise ScenarioError(f'{where}: {key} must be a number, got {value!r}')
    if minimum is not None and value <= minimum:
        raise ScenarioError(f'{where}: {key} must be > {minimum}, got {value!r}')
    return float(value)


def _names(data, key, where) -> tuple:
    """Turn a scenario name or a list of them into a tuple of names ('' or missing: none)."""
    value = data.get(key) or ()
    names = (value,) if isinstance(value, str) else value
    if not isinstance(names, (list, tuple)) or not all(
            isinstance(n, str) and n for n in names):
        raise ScenarioError(f'{where}: {key} must be a scenario name or a list of them, '
                            f'got {value!r}')
    return tuple(names)


def _staircase(data, where):
    """(levels, dwell_s) of the `staircase:` section, or ((), 0.0) without one."""
    section = data.get('staircase')
    if section is None:
        return (), 0.0
    if not isinstance(section, dict) or set(section) - {'levels', 'dwell_s'}:
        raise ScenarioError(f'{where}: staircase must be a mapping with levels and dwell_s, '
                            f'got {section!r}')
    levels = section.get('levels')
    if not isinstance(levels, list) or not levels:
        raise ScenarioError(f'{where}: staircase.levels must be a non-empty list of angles '
                            f'[rad] or max, got {levels!r}')
    out = []
    for level in levels:
        if level == 'max':
            out.append(None)
        elif (isinstance(level, (int, float)) and not isinstance(level, bool)
              and math.isfinite(level) and level >= 0.0):
            out.append(float(level))
        else:
            raise ScenarioError(f'{where}: staircase level {level!r} must be an angle >= 0 '
                                "[rad] or 'max' (the reachable maximum)")
    return tuple(out), _number(section, 'dwell_s', where, minimum=0.0)


def _mapping(data, key, where):
    value = data.get(key) or {}
    if not isinstance(value, dict):
        raise ScenarioError(f'{where}: {key} must be a mapping, got {value!r}')
    return dict(value)


def load_scenario(name_or_path: str, directory: Path | None = None) -> Scenario:
    """Parse and check a scenario file; ScenarioError says what is wrong."""
    path = scenario_path(name_or_path, directory)
    try:
        data = yaml.safe_load(path.read_text('utf8'))
    except (OSError, yaml.YAMLError) as exc:
        raise ScenarioError(f'cannot read {path}: {exc}') from exc
    if not isinstance(data, dict) or not isinstance(data.get('scenario'), dict):
        raise ScenarioError(f"{path}: top-level key 'scenario:' missing")
    s = data['scenario']
    where = str(path)
    name = str(s.get('name', path.stem[len('scenario_'):]))
    if not _NAME.match(name):
        raise ScenarioError(f'{where}: name must be letters, digits, _; got {name!r}')
    controller = _mapping(s, 'controller', where)
    config = controller.pop('config', '')
    overrides = controller.pop('parameters', {}) or {}
    if controller:
        raise ScenarioError(f'{where}: unknown controller keys {sorted(controller)}')
    record = _mapping(s, 'record', where)
    decimation = record.get('image_decimation', 1)
    if not isinstance(decimation, int) or decimation < 1:
        raise ScenarioError(f'{where}: record.image_decimation must be an integer >= 1')
    levels, dwell_s = _staircase(s, where)
    if levels:
        for key in ('duration_s', 'reference_rad', 'ramp_s'):
            if key in s:
                raise ScenarioError(f'{where}: {key} has no meaning for a staircase (it lasts '
                                    'len(levels) x dwell_s)')
        first = levels[0]
        duration_s, reference_rad, ramp_s = len(levels) * dwell_s, first or 0.0, 0.0
    else:
        duration_s = _number(s, 'duration_s', where, minimum=0.0)
        reference_rad = _number(s, 'reference_rad', where)
        ramp_s = _number(s, 'ramp_s', where, minimum=0.0) if 'ramp_s' in s else 0.0
        if ramp_s > duration_s:
            raise ScenarioError(f'{where}: ramp_s ({ramp_s:g}) must not exceed duration_s '
                                f'({duration_s:g})')
    return Scenario(
        name=name, description=str(s.get('description', '')).strip(),
        duration_s=duration_s, reference_rad=reference_rad,
        plant=_mapping(s, 'plant', where), estimator=_mapping(s, 'estimator', where),
        controller_config=str(config), controller=dict(overrides),
        record_images=bool(record.get('images', True)), image_decimation=decimation,
        compare_with=_names(s, 'compare_with', where),
        followed_by=_names(s, 'followed_by', where), path=str(path),
        ramp_s=ramp_s, levels=levels, dwell_s=dwell_s)


def parameter_file_text(node_name: str, values: dict, comment: str = '') -> str:
    """Write a ROS 2 parameter file for one node (`<node>: ros__parameters: ...`)."""
    text = yaml.safe_dump({node_name: {'ros__parameters': dict(values)}}, sort_keys=False)
    header = ''.join(f'# {line}\n' for line in comment.splitlines()) if comment else ''
    return header + text


def package_config(package: str, filename: str) -> Path:
    """Return an installed config file of another package; ScenarioError listing what exists."""
    from ament_index_python.packages import (PackageNotFoundError,
                                             get_package_share_directory)
    try:
        directory = Path(get_package_share_directory(package)) / 'config'
    except PackageNotFoundError as exc:
        raise ScenarioError(f"package '{package}' is not installed: {exc}") from exc
    path = directory / filename
    if not path.is_file():
        found = sorted(p.name for p in directory.glob('*.yaml')) if directory.is_dir() else []
        raise ScenarioError(f"{package} has no config/{filename}; it has: "
                            f'{", ".join(found) or "none"}')
    return path


def parameters_in_file(path: Path, node_name: str) -> dict:
    """ros__parameters of `node_name` (or of '/**') in a ROS 2 parameter file."""
    data = yaml.safe_load(Path(path).read_text('utf8')) or {}
    merged = {}
    for key in ('/**', node_name, '/' + node_name):
        section = data.get(key)
        if isinstance(section, dict):
            merged.update(section.get('ros__parameters') or {})
    return merged


def controller_values(scenario: Scenario) -> dict:
    """Return the controller's parameters in this scenario: its config file, then overrides."""
    values = {}
    if scenario.controller_config:
        values.update(parameters_in_file(
            package_config('operator_controller', scenario.controller_config), 'controller'))
    values.update(scenario.controller)
    return values


def plant_values(scenario: Scenario) -> dict:
    """Return the plant's parameters in this scenario: plant_sim's plant.yaml, then its own."""
    values = parameters_in_file(package_config('plant_sim', 'plant.yaml'), 'plant')
    values.update(scenario.plant)
    return values
