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

"""operator_controller: one update() step, and the headless staircase against its acceptance.

Step cost: the default operator loop, the linearised PI, the paper loop and
the baseline PI, in microseconds, against a bare Python call. Acceptance
(headless, plant_sim with the DDS latency, actuator_bringup's
controller_study): worst step of the staircase per camera rate and true E,
settling time and overshoot, against the baseline PI's in the same run. The
same figures over DDS are the experiment runner's benchmark.
"""

from benchlib import median_time_s

from actuator_model import TABLE1
from operator_controller import (BaselinePI, ControllerParameters, LinearisedPI,
                                 OperatorLoopController, PaperLoopController)

TARGET_US = 100.0  # 1 % of the 10 ms period at 100 Hz


def _stepper(controller, angles, references=None):
    count = len(angles)
    refs = references or [3.0] * count
    state = {'i': 0}

    def step():
        i = state['i']
        controller.update(angles[i], refs[i])
        state['i'] = (i + 1) % count
    return step


def _step_costs(report):
    nominal = TABLE1.replace(dead_zone_pa=2000.0)
    angles = [0.03 * k for k in range(100)]  # 0 .. 2.97 rad: mixes saturated and free steps
    number = 5000

    def bare(y, r):
        return y - r
    bare_s = median_time_s(_stepper(type('B', (), {'update': staticmethod(bare)})(), angles),
                           repeat=7, number=number)
    cases = (
        ('operator loop, 10 Hz', OperatorLoopController(
            ControllerParameters(actuator=nominal, sample_period_s=0.1)), None),
        ('operator loop, 100 Hz', OperatorLoopController(
            ControllerParameters(actuator=nominal, sample_period_s=0.01)), None),
        ('linearised PI', LinearisedPI(ControllerParameters(mode='linearised_pi',
                                                            actuator=nominal)), None),
        ('paper loop', PaperLoopController(ControllerParameters(mode='paper_loop',
                                                                actuator=nominal)), None),
        ('baseline PI', BaselinePI(ControllerParameters(mode='pi', actuator=nominal)), None),
        ('operator loop, 10 Hz, reference changing every step', OperatorLoopController(
            ControllerParameters(actuator=nominal)), [0.5 + 0.025 * k for k in range(100)]),
    )
    for name, controller, refs in cases:
        value = median_time_s(_stepper(controller, angles, refs), repeat=7, number=number)
        report.add('operator_controller', f'{name}: one update() step', value * 1e6, 'us',
                   baseline='bare Python function call through the same harness',
                   baseline_value=bare_s * 1e6, target=f'<= {TARGET_US:g} us',
                   met=value * 1e6 <= TARGET_US,
                   note='clamp + (operator loop) Z of eq. 10, reference model, PI, '
                        'feed-forward calibration')


def _acceptance(report):
    from actuator_bringup import controller_study as study
    from plant_sim.staircase import worst_step
    operator, pi = study.CASES['operator'], study.CASES['pi']
    for rate in study.RATES_HZ:
        limit = study.ACCEPT_SETTLING_S[rate]
        for factor in study.E_FACTORS:
            settle, over, sse = worst_step(study.run_case(operator, factor, rate).steps)
            pi_settle, pi_over, _ = worst_step(study.run_case(pi, factor, rate).steps)
            label = f'staircase {rate:g} Hz, true E x{factor:.1f}'
            met = settle <= limit and over <= study.ACCEPT_OVERSHOOT \
                and sse <= study.ACCEPT_SSE_RAD
            report.add('controller staircase (headless)', f'{label}: worst settling', settle, 's',
                       baseline="baseline PI's worst settling", baseline_value=pi_settle,
                       target=f'<= {limit:g} s, overshoot <= 5 %, sse <= 0.01 rad', met=met,
                       note=f'operator worst overshoot {100 * over:.1f} % (PI {100 * pi_over:.1f}'
                            f' %), worst steady-state error {sse:.4f} rad; latency '
                            f'{study.DEFAULT_COMMAND_LATENCY_S * 1e3:g} ms, noise 0.005 rad')
            report.add('controller staircase (headless)', f'{label}: worst overshoot',
                       100 * over, '%', baseline="baseline PI's worst overshoot",
                       baseline_value=100 * pi_over)


def run(report):
    _step_costs(report)
    _acceptance(report)
