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

"""actuator_model is pure Python: no rclpy, and scipy/matplotlib only on first use."""

import pathlib
import re
import subprocess
import sys

import pytest

PACKAGE_DIR = pathlib.Path(__file__).resolve().parent.parent / 'actuator_model'


def test_no_rclpy_in_package_sources():
    sources = sorted(PACKAGE_DIR.glob('*.py'))
    assert len(sources) >= 6
    offenders = [p.name for p in sources
                 if re.search(r'^\s*(import|from)\s+rclpy', p.read_text(), re.MULTILINE)]
    assert offenders == []


@pytest.mark.process
def test_import_loads_neither_rclpy_nor_scipy_nor_matplotlib():
    code = ('import sys, actuator_model; '
            'print(sorted(m for m in ("rclpy", "scipy", "matplotlib") if m in sys.modules))')
    result = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                            timeout=60, check=True)
    assert result.stdout.strip() == '[]'
