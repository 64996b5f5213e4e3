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

"""EstimatorParameters <-> ROS 2 parameter YAML (`/**: ros__parameters: ...`)."""

import yaml

from .node_parameters import estimator_parameters
from .parameters import EstimatorParameters

#: node name of `ros2 run angle_estimator estimator`
NODE_NAME = 'estimator'
#: top-level key of the files written here: any node name in any namespace
FILE_KEY = '/**'


def parameters_to_yaml(params: EstimatorParameters, comment: str = '') -> str:
    """YAML text loadable with `--ros-args --params-file` for the estimator node."""
    text = yaml.safe_dump({FILE_KEY: {'ros__parameters': params.to_dict()}}, sort_keys=False)
    if comment:
        text = ''.join(f'# {line}\n' for line in comment.splitlines()) + text
    return text


def parameters_from_yaml(text: str, base: EstimatorParameters = None) -> EstimatorParameters:
    """EstimatorParameters from a parameter file's text (keys `estimator` or `/**`).

    The node's own keys (warn_period_s, image_transport, joint_name) are
    checked and otherwise ignored, so the node's file is accepted as it is;
    unknown keys raise ValueError naming them; missing ones keep `base`.
    """
    data = yaml.safe_load(text) or {}
    section = None
    for key in (NODE_NAME, '/' + NODE_NAME, '/**'):
        if isinstance(data.get(key), dict):
            section = data[key].get('ros__parameters', {})
            break
    if section is None:
        raise ValueError(f"no '{NODE_NAME}: ros__parameters:' section in the parameter file")
    return estimator_parameters(section, base)


def load_parameters(path) -> EstimatorParameters:
    """`parameters_from_yaml` of a file."""
    with open(path, encoding='utf-8') as stream:
        return parameters_from_yaml(stream.read())
