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

"""Simulated pneumatic bending actuator for tests and design without hardware.

Regulator lag, tube delay, dead zone and bending dynamics (`dynamics`), a
headless closed-loop runner (`closed_loop`), step metrics (`metrics`), a
rendered camera (`camera`), the node's parameter mapping (`parameters`),
simulation time (`sim_clock`) and diagnostics counters (`plant_status`), all
pure Python; `plant_node` is the ROS 2 node (with the glue in `frame_output`
and `clock_output`).
"""
