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

"""Actuator parameters (Table 1 of Sudani, Deng, Wakimoto, Actuators 2018, 7, 26).

All values in SI. Table 1's "l, initial length 0.66 mm" is the length of one
bellow unit: eqs. (3)-(4) use it per unit and the whole actuator is n*l long.
"""

import dataclasses
import math
import numbers
import pathlib
from dataclasses import dataclass

import yaml

#: File name of the Table 1 configuration installed in share/actuator_model/config/.
TABLE1_YAML = 'table1.yaml'


@dataclass(frozen=True)
class ActuatorParameters:
    """Geometry and material of the actuator, SI units.

    Paper symbols: l=unit_length_m, t=thickness_m, r1=small_inner_radius_m,
    R1=small_radius_m, r2=large_inner_radius_m, R2=large_radius_m,
    n=n_bellows, E=youngs_modulus_pa. dead_zone_pa is the low-pressure dead
    zone seen in the experiment (Figs. 5 and 12): p_eff = max(0, p - p_dead).
    """

    unit_length_m: float = 0.66e-3
    thickness_m: float = 0.15e-3
    small_inner_radius_m: float = 0.25e-3
    small_radius_m: float = 0.325e-3
    large_inner_radius_m: float = 0.85e-3
    large_radius_m: float = 0.925e-3
    n_bellows: int = 11
    youngs_modulus_pa: float = 0.96e6
    dead_zone_pa: float = 0.0

    def __post_init__(self):
        validate(self)
        # Store plain Python numbers (numpy scalars are accepted but would not dump to YAML).
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            object.__setattr__(self, field.name,
                               int(value) if field.name == 'n_bellows' else float(value))

    @property
    def length_m(self) -> float:
        """Straight length of the whole actuator, n*l."""
        return self.n_bellows * self.unit_length_m

    def replace(self, **changes) -> 'ActuatorParameters':
        """Return a copy with some fields changed (validated)."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, values: dict) -> 'ActuatorParameters':
        """Build from a mapping; unknown keys are an error naming them."""
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ValueError(f'unknown actuator parameter(s): {", ".join(unknown)}; '
                             f'known: {", ".join(sorted(known))}')
        return cls(**values)

    @classmethod
    def from_yaml(cls, path) -> 'ActuatorParameters':
        """Load from a YAML file with the field names as keys (missing keys keep Table 1)."""
        with open(path, encoding='utf-8') as stream:
            data = yaml.safe_load(stream) or {}
        if not isinstance(data, dict):
            raise ValueError(f'{path}: expected a mapping of parameter names to values')
        data = data.get('actuator', data)
        if not isinstance(data, dict):
            raise ValueError(f"{path}: 'actuator' must be a mapping of parameter names to values")
        return cls.from_dict({key: _number_from_yaml(key, value) for key, value in data.items()})

    def to_yaml(self, path, extra: dict = None) -> None:
        """Write {'actuator': fields} (plus optional top-level `extra` sections) to YAML.

        from_yaml reads only the 'actuator' section, so extra sections (e.g. fit
        statistics) do not stop the file from loading.
        """
        document = {'actuator': self.to_dict()}
        for key, value in (extra or {}).items():
            if key == 'actuator':
                raise ValueError("extra section may not be called 'actuator'")
            document[key] = value
        with open(path, 'w', encoding='utf-8') as stream:
            yaml.safe_dump(document, stream, sort_keys=False)


def _number_from_yaml(key, value):
    # YAML 1.1 (PyYAML) reads "0.96e6" or "1e-3" as strings: accept them as numbers.
    if isinstance(value, str):
        try:
            number = float(value)
        except ValueError:
            return value  # validate() names the field and the bad value
        if key == 'n_bellows' and number.is_integer():
            return int(number)
        return number
    return value


def default_config_path(name: str = TABLE1_YAML) -> pathlib.Path:
    """Path of a configuration file of this package (share/actuator_model/config/<name>).

    Uses the ament index when the package is installed, else the source tree.
    """
    try:
        from ament_index_python.packages import get_package_share_directory
        path = pathlib.Path(get_package_share_directory('actuator_model')) / 'config' / name
        if path.exists():
            return path
    except (ImportError, LookupError, ValueError):
        pass
    return pathlib.Path(__file__).resolve().parent.parent / 'config' / name


def _require(condition: bool, message: str) -> None:
    if not condition:
        raise ValueError(message)


def validate(params: ActuatorParameters) -> None:
    """Raise ValueError naming the field and value if the parameters are not physical."""
    lengths = ('unit_length_m', 'thickness_m', 'small_inner_radius_m', 'small_radius_m',
               'large_inner_radius_m', 'large_radius_m', 'youngs_modulus_pa')
    for name in lengths + ('dead_zone_pa',):
        value = getattr(params, name)
        # numbers.Real accepts numpy floats and ints too; bool is not a length.
        _require(isinstance(value, numbers.Real) and not isinstance(value, bool),
                 f'{name} must be a number, got {value!r}')
        _require(math.isfinite(value), f'{name} must be finite, got {value!r}')
    for name in lengths:
        value = getattr(params, name)
        _require(value > 0, f'{name} must be > 0, got {value!r}')
    _require(params.dead_zone_pa >= 0, f'dead_zone_pa must be >= 0, got {params.dead_zone_pa!r}')
    n = params.n_bellows
    _require(isinstance(n, numbers.Integral) and not isinstance(n, bool) and n >= 1,
             f'n_bellows must be an integer >= 1, got {n!r}')
    r1t = params.small_inner_radius_m + params.thickness_m
    _require(r1t < params.large_inner_radius_m,
             'small_inner_radius_m + thickness_m must be < large_inner_radius_m, got '
             f'{params.small_inner_radius_m!r} + {params.thickness_m!r} = {r1t!r} >= '
             f'{params.large_inner_radius_m!r}')
    _require(params.small_radius_m < params.large_radius_m,
             f'small_radius_m must be < large_radius_m, got {params.small_radius_m!r} >= '
             f'{params.large_radius_m!r}')


#: Table 1 of the paper, no dead zone.
TABLE1 = ActuatorParameters()
