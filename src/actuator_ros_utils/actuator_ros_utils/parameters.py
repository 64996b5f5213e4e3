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

"""Declare ParamSpecs on a node and validate updates at run time."""

import sys

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
from rclpy.parameter import Parameter

from .param_spec import ParamSpec, check_value, help_text, unknown_names, unknown_names_text


def descriptor(spec: ParamSpec) -> ParameterDescriptor:
    """ParameterDescriptor with description, unit and range of `spec`."""
    text = spec.full_description
    if spec.range_text:
        text += f'; {spec.range_text}'
    desc = ParameterDescriptor(description=text, read_only=spec.read_only)
    if spec.choices:
        # Where ros2 param describe and parameter UIs show a string's allowed values.
        desc.additional_constraints = 'one of: ' + ', '.join(spec.choices)
    default = spec.default
    has_range = spec.min_value is not None or spec.max_value is not None
    if has_range and isinstance(default, float):
        desc.floating_point_range = [FloatingPointRange(
            from_value=float(-sys.float_info.max if spec.min_value is None else spec.min_value),
            to_value=float(sys.float_info.max if spec.max_value is None else spec.max_value),
            step=0.0)]
    elif has_range and isinstance(default, int) and not isinstance(default, bool):
        desc.integer_range = [IntegerRange(
            from_value=int(-2**62 if spec.min_value is None else spec.min_value),
            to_value=int(2**62 if spec.max_value is None else spec.max_value), step=1)]
    return desc


def _coerce(spec: ParamSpec, value):
    # YAML writes 1 for 1.0; accept integers for float parameters.
    if isinstance(spec.default, float) and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    return value


def declare_parameters(node, specs, reject_unknown: bool = True) -> dict:
    """Declare every spec on `node`; return {name: value} after overrides.

    An override (YAML or -p) that fails its spec raises ValueError naming it:
    a node must not start with a value it would refuse at run time. With
    `reject_unknown` (the default; pass False only if the node declares more
    parameters later and calls `reject_unknown_overrides` itself), an
    override that names no declared parameter raises ValueError too.
    """
    values = {}
    for spec in specs:
        param = node.declare_parameter(spec.name, spec.default, descriptor(spec),
                                       ignore_override=False)
        value = _coerce(spec, param.value)
        error = check_value(spec, value)
        if error:
            raise ValueError(f'parameter {spec.name}: {error}')
        values[spec.name] = value
    if reject_unknown:
        reject_unknown_overrides(node)
    return values


def reject_unknown_overrides(node, *others) -> None:
    """ValueError (one line, closest names) if an override names no declared parameter.

    rclpy keeps the overrides that apply to this node (params files with its
    name or a wildcard, `-p`) in `Node._parameter_overrides`; there is no
    public accessor in Jazzy. Names rclpy itself declares (use_sim_time,
    start_type_description_service) count as declared. With `others` (the
    other nodes of one process, which all see a `/**` file's keys), a name
    counts as declared if any of the nodes declares it.
    """
    nodes = (node, *others)
    declared = set()
    for each in nodes:
        declared.update(each.list_parameters([], 0).names)  # depth 0: every declared name
    for each in nodes:
        overrides = getattr(each, '_parameter_overrides', None) or {}
        unknown = unknown_names(overrides, sorted(declared))
        if unknown:
            raise ValueError(unknown_names_text(unknown, each.get_fully_qualified_name()))


def make_set_parameters_callback(specs, apply):
    """Return a callback for `node.add_on_set_parameters_callback`.

    Each update is checked against its spec; then `apply(new_values)` is
    called with {name: value} for the parameters in this update. `apply`
    returns None to accept (and must then have applied them) or a reason
    string to reject, in which case nothing may have changed.
    """
    by_name = {spec.name: spec for spec in specs}

    def callback(parameters):
        updates = {}
        for param in parameters:
            spec = by_name.get(param.name)
            if spec is None:
                continue  # e.g. use_sim_time: not ours to judge
            value = _coerce(spec, param.value)
            if param.type_ == Parameter.Type.NOT_SET:
                return SetParametersResult(successful=False,
                                           reason=f'{param.name} cannot be undeclared')
            error = check_value(spec, value)
            if error:
                return SetParametersResult(successful=False, reason=error)
            updates[param.name] = value
        if not updates:
            return SetParametersResult(successful=True)
        try:
            reason = apply(updates)
        except ValueError as exc:
            reason = str(exc)
        if reason:
            return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    return callback


def changed(updates: dict, values: dict) -> dict:
    """Return the updates whose value differs from the one in force (`values`).

    A node's `apply` starts with this: setting a parameter to the value it
    has (`ros2 param load` of the node's own `ros2 param dump`) changes
    nothing, not even the state a re-configuration would reset.
    """
    return {name: value for name, value in updates.items()
            if name not in values or values[name] != value
            or type(values[name]) is not type(value)}


def exit_if_help(argv, program: str, summary: str, specs) -> None:
    """Print usage and exit 0 when argv asks for --help/-h (before any ROS start-up)."""
    args = list(sys.argv if argv is None else argv)
    user_args = args[:args.index('--ros-args')] if '--ros-args' in args else args
    if '--help' in user_args or '-h' in user_args:
        print(help_text(program, summary, specs))
        sys.exit(0)
