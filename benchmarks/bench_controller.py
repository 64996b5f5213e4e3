"""operator_controller: one controller step (update) in microseconds, operator vs baseline PI."""

from benchlib import median_time_s

from actuator_model import TABLE1
from operator_controller import BaselinePI, ControllerParameters, OperatorController

TARGET_US = 20.0


def _stepper(controller, angles, references=None):
    count = len(angles)
    refs = references or [3.0] * count
    state = {'i': 0}

    def step():
        i = state['i']
        controller.update(angles[i], refs[i])
        state['i'] = (i + 1) % count
    return step


def run(report):
    nominal = TABLE1.replace(dead_zone_pa=2000.0)
    angles = [0.03 * k for k in range(100)]  # 0 .. 2.97 rad: mixes saturated and free steps
    number = 20000

    def bare(y, r):
        return y - r
    bare_s = median_time_s(_stepper(type('B', (), {'update': staticmethod(bare)})(), angles),
                           repeat=7, number=number)
    pi_s = median_time_s(_stepper(BaselinePI(ControllerParameters(mode='pi', actuator=nominal)),
                                  angles), repeat=7, number=number)
    op_s = median_time_s(_stepper(OperatorController(ControllerParameters(actuator=nominal)),
                                  angles), repeat=7, number=number)
    ramp = [0.5 + 0.025 * k for k in range(100)]  # a new reference every step: K recomputed
    op_ramp_s = median_time_s(_stepper(OperatorController(ControllerParameters(actuator=nominal)),
                                       angles, ramp), repeat=7, number=number)
    for name, value in (('operator controller', op_s), ('baseline PI', pi_s),
                        ('operator controller, reference changing every step', op_ramp_s)):
        report.add('operator_controller', f'{name}: one update() step', value * 1e6, 'us',
                   baseline='bare Python function call through the same harness',
                   baseline_value=bare_s * 1e6, target=f'<= {TARGET_US:g} us',
                   met=value * 1e6 <= TARGET_US,
                   note='clamp + anti-windup + (operator) eqs. 17-20 with scheduled K')
    report.add('operator_controller', 'operator step / PI step', op_s / pi_s, 'x',
               note='cost of the operator inner loop over a plain PI, same run')
