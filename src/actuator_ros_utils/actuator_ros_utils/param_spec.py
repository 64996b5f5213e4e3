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

"""Parameter specifications and their validation, without rclpy.

A ParamSpec says everything a node declares about one parameter: default,
description, unit, numeric range or allowed choices. `check_value` is the pure
validation used both at declaration (values from a YAML file) and for updates
at run time, so a bad value is refused the same way wherever it comes from.
"""

import difflib
import math
import numbers
from dataclasses import dataclass
from typing import Optional, Tuple


@dataclass(frozen=True)
class ParamSpec:
    """One node parameter: name, default, description, unit and allowed values.

    `min_value`/`max_value` bound numbers (inclusive); `choices` restricts
    strings; `read_only` parameters can only be set at start-up.
    """

    name: str
    default: object
    description: str
    unit: str = ''
    min_value: Optional[float] = None
    max_value: Optional[float] = None
    choices: Optional[Tuple[str, ...]] = None
    read_only: bool = False

    def __post_init__(self):
        error = check_value(self, self.default)
        if error:
            raise ValueError(f'default of parameter {self.name!r} is invalid: {error}')

    @property
    def full_description(self) -> str:
        unit = f' [{self.unit}]' if self.unit else ''
        return f'{self.description}{unit}'

    @property
    def range_text(self) -> str:
        if self.choices:
            return 'one of ' + ', '.join(self.choices)
        if self.min_value is not None or self.max_value is not None:
            low = '-inf' if self.min_value is None else f'{self.min_value:g}'
            high = 'inf' if self.max_value is None else f'{self.max_value:g}'
            return f'[{low}, {high}]'
        return ''


def is_real(value) -> bool:
    """Tell whether `value` is a real number: any numbers.Real, not a bool.

    numpy floats and ints count too; numpy.bool_ is not one. The one number check of every
    parameter dataclass and spec.
    """
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def is_finite_real(value) -> bool:
    """`is_real` and finite."""
    return is_real(value) and math.isfinite(value)


def check_value(spec: ParamSpec, value) -> Optional[str]:
    """None if `value` is acceptable for `spec`, else the reason it is not."""
    default = spec.default
    if isinstance(default, bool):
        if not isinstance(value, bool):
            return f'{spec.name} must be a bool, got {value!r}'
        return None
    if isinstance(default, float):
        if not is_real(value):
            return f'{spec.name} must be a number, got {value!r}'
        if not math.isfinite(value):
            return f'{spec.name} must be finite, got {value!r}'
    elif isinstance(default, int):
        if not isinstance(value, numbers.Integral) or isinstance(value, bool):
            return f'{spec.name} must be an integer, got {value!r}'
    elif isinstance(default, str):
        if not isinstance(value, str):
            return f'{spec.name} must be a string, got {value!r}'
        if spec.choices and value not in spec.choices:
            return f'{spec.name} must be one of {", ".join(spec.choices)}, got {value!r}'
        return None
    elif isinstance(default, (list, tuple)):
        if not isinstance(value, (list, tuple)):
            return f'{spec.name} must be a list, got {value!r}'
        return None
    if spec.min_value is not None and value < spec.min_value:
        bound = f'{spec.name} must be >= {spec.min_value:g} {spec.unit}'.rstrip()
        return bound + f', got {value!r}'
    if spec.max_value is not None and value > spec.max_value:
        bound = f'{spec.name} must be <= {spec.max_value:g} {spec.unit}'.rstrip()
        return bound + f', got {value!r}'
    return None


def help_text(program: str, summary: str, specs) -> str:
    """Usage text listing every parameter with default, unit and range."""
    lines = [f'usage: {program} [--ros-args --params-file FILE.yaml -p NAME:=VALUE ...]', '',
             summary, '', 'parameters:']
    for spec in specs:
        extra = f' {spec.range_text}' if spec.range_text else ''
        lines.append(f'  {spec.name} (default {spec.default!r}{extra}): {spec.full_description}')
    return '\n'.join(lines)


def unknown_names(given, declared) -> list:
    """[(name, [closest declared names])] for every name in `given` not in `declared`.

    Used on a node's parameter overrides (params file, `-p`) after it has
    declared everything: a misspelled key must refuse start-up, not be ignored.
    """
    declared = sorted(set(declared))
    return [(name, difflib.get_close_matches(name, declared, n=3, cutoff=0.6))
            for name in sorted(set(given) - set(declared))]


def unknown_names_text(unknown, node_name: str) -> str:
    """One line naming every unknown key and its closest declared names."""
    parts = []
    for name, close in unknown:
        hint = f' (did you mean {" or ".join(close)}?)' if close else ''
        parts.append(f'{name!r}{hint}')
    noun = 'parameter' if len(unknown) == 1 else 'parameters'
    return f'unknown {noun} for node {node_name}: {", ".join(parts)}'
