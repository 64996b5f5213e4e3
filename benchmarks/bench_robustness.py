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

"""Robustness of every controller mode on the declared uncertainty set, headless.

The plants of plant_sim.uncertainty (TUNING set: what the defaults were tuned
on; HELD-OUT set: never used for tuning, fixed seeds), each running the
staircase with a fresh controller (actuator_bringup.plant_set.run_plant:
10 Hz, the DDS frame -> command latency, the plant's late samples and
jitter). Prints, per mode and set, the fraction of plants whose every step
settles within 1.5 s with overshoot <= 5 %, the median and worst of the
per-plant worst settling, and the project's rig at E x0.8/1.0/1.2 against
1.0 s / 5 %. About 2-4 minutes on 2 cores.

"The angle d samples late" is read strictly (plant_sim.uncertainty): d
camera periods beyond the rig's own frame -> command latency; the rig is
d = 0. --margins prints the PI loop's spectral radius at the corners of the
set instead. The DDS counterpart (a fresh controller process per plant,
plant_sim's camera latency for d) is benchmarks/bench_robustness_dds.py.
"""

import argparse
import math
import time

from operator_controller import ControllerParameters
from actuator_bringup.plant_set import OVERSHOOT_LIMIT, run_set, scheduled_margins, summarise
from plant_sim.uncertainty import held_out_set, nominal, tuning_set

MODES = ('operator', 'linearised_pi', 'pi')
RIG_E = (0.8, 1.0, 1.2)
SECTION = 'robustness on the declared set, headless'
TARGET_FRACTION = 0.9
RIG_LIMIT_S = 1.0


def margins(kp, ki_per_s, period_s=0.1, latency_s=0.009 + 0.015):
    """Return the spectral radius of the sampled PI loop at the corners of the declared set.

    stability.pi_loop_matrix, linearised: per (extra samples late, loop gain) the worst
    over the corners of lag, tube delay, bending omega_n and zeta; latency = DDS 9 ms +
    15 ms jitter.
    """
    import itertools
    from operator_controller.stability import LagModel, pi_loop_spectral_radius
    from plant_sim import uncertainty as u
    rows = []
    for late in (0, 1, 2, 3):
        for gain in (1 / u.E_FACTOR_RANGE[1], 1.0, 1 / u.E_FACTOR_RANGE[0]):
            worst = max(pi_loop_spectral_radius(kp, ki_per_s, period_s, gain,
                                                LagModel(lag, tube, wn, zeta), latency_s, late)
                        for lag, tube, wn, zeta in itertools.product(
                            u.REGULATOR_LAG_RANGE_S, u.TUBE_DELAY_RANGE_S,
                            u.NATURAL_FREQUENCY_RANGE_RAD_S, u.DAMPING_RANGE))
            rows.append((late, gain, worst))
    return rows


#: The oracle study's integral gate: held while M's output is this far from its input [Pa].
ORACLE_GATE_PA = 100.0


def oracle_table(first=24, last=96) -> str:
    """Return the oracle study's table (markdown) on tuning plants first+1..last.

    plant_set.oracle_run: F = each plant's true static line, with and without the
    default's feedback, 5 % off in slope without it, and with the feedback's integral
    held while the reference model M is in transit (F exact, 3 and 10 % off, and the
    default's own F), beside the default itself (F and M from its model bank) and the
    loop without the bank. The oracle rows are of the loop without the bank.
    Tuning seeds only: the study says where the design loses plants, it is not a figure
    of the held-out set.
    """
    from actuator_bringup.plant_set import oracle_run
    params = ControllerParameters()
    cases = tuning_set(last)[first:]
    rows = [('default (F and M from the model bank)', run_set(params, cases)),
            ('without the model bank (prior F, calibrated at rest, feedback)',
             run_set(params.replace(model_bank=False), cases))]
    gate = {'integral_gate_pa': ORACLE_GATE_PA}
    for label, kwargs in (
            ('F = true line, no feedback', {'feedback': False}),
            ('F = true line x1.05, no feedback', {'feedback': False, 'gain_error': 0.05}),
            ('F = true line x0.95, no feedback', {'feedback': False, 'gain_error': -0.05}),
            ("F = true line, the default's feedback", {}),
            ('F = true line, integral held while M is in transit', gate),
            ('F = true line x1.03, integral held in transit', {**gate, 'gain_error': 0.03}),
            ('F = true line x0.97, integral held in transit', {**gate, 'gain_error': -0.03}),
            ('F = true line x1.10, integral held in transit', {**gate, 'gain_error': 0.10}),
            ('F = true line x0.90, integral held in transit', {**gate, 'gain_error': -0.10}),
            ("the default's own F (prior, calibrated at rest), integral held in transit",
             {**gate, 'true_feedforward': False})):
        rows.append((label, [oracle_run(params, c, **kwargs) for c in cases]))
    lines = [f'| tuning plants {first + 1}-{last} | passed | median worst settling [s] | '
             'worst overshoot [%] |', '|---|---:|---:|---:|']
    for label, runs in rows:
        s = summarise(runs)
        lines.append(f'| {label} | {s.passed}/{s.plants} | {_fmt(s.median_settling_s)} | '
                     f'{100 * s.worst_overshoot:.1f} |')
    return '\n'.join(lines)


def _fmt(value):
    return 'never' if not math.isfinite(value) else f'{value:.2f}'


def measure(modes=MODES, plants=24, shift=0):
    """Return {mode: {'tuning': SetSummary, 'held-out': SetSummary, 'rig': [PlantRun]}}."""
    results = {}
    for mode in modes:
        params = ControllerParameters(mode=mode)
        results[mode] = {}
        for name, cases in (('tuning', tuning_set(plants)), ('held-out', held_out_set(plants))):
            cases = [c.replace(late_samples=c.late_samples - shift) for c in cases]
            results[mode][name] = summarise(run_set(params, cases))
        results[mode]['rig'] = run_set(params, [nominal().replace(e_factor=e) for e in RIG_E])
    return results


def tables(results) -> str:
    """Return the set table and the rig table (markdown) of measure()'s results."""
    lines = ['| mode | set | passed | median worst settling [s] | worst settling [s] | '
             'median worst overshoot [%] | worst overshoot [%] |',
             '|---|---|---:|---:|---:|---:|---:|']
    for mode, sets in results.items():
        for name in ('tuning', 'held-out'):
            s = sets[name]
            lines.append(f'| {mode} | {name} | {s.passed}/{s.plants} ({100 * s.fraction:.0f} %) | '
                         f'{_fmt(s.median_settling_s)} | {_fmt(s.worst_settling_s)} | '
                         f'{100 * s.median_overshoot:.1f} | {100 * s.worst_overshoot:.1f} |')
    lines += ['', '| mode | rig E x0.8 | rig E x1.0 | rig E x1.2 |', '|---|---|---|---|']
    for mode, sets in results.items():
        lines.append(f'| {mode} | ' + ' | '.join(
            f'{_fmt(r.settling_s)} s / {100 * r.overshoot:.1f} %' for r in sets['rig']) + ' |')
    return '\n'.join(lines)


def run(report, plants=24):
    """Add the headless figures (default vs the baselines, held-out and rig) to `report`."""
    start = time.monotonic()
    results = measure(plants=plants)
    held = results['operator']['held-out']
    base = results['linearised_pi']['held-out']
    report.add(SECTION, 'operator (default): held-out plants passing (every step <= 1.5 s, '
               '<= 5 %)', 100 * held.fraction, '%', target='>= 90 %',
               met=held.fraction >= TARGET_FRACTION,
               note=f'{held.passed}/{held.plants} held-out plants (seeds 9000-), strict reading '
                    'of "late"; `python benchmarks/bench_robustness.py`')
    report.add(SECTION, 'operator (default): held-out median worst-step settling',
               held.median_settling_s, 's', baseline='linearised_pi',
               baseline_value=base.median_settling_s, target="ahead of linearised_pi's",
               met=held.median_settling_s < base.median_settling_s)
    for r in results['operator']['rig']:
        report.add(SECTION, f'operator (default): rig E x{r.case.e_factor:.1f} worst settling',
                   r.settling_s, 's', target=f'<= {RIG_LIMIT_S:g} s, overshoot <= 5 %',
                   met=r.settling_s <= RIG_LIMIT_S and r.overshoot <= OVERSHOOT_LIMIT,
                   note=f'rig E x{r.case.e_factor:.1f}: worst overshoot {100 * r.overshoot:.1f} %')
    report.text(SECTION, tables(results) + f'\n\n({time.monotonic() - start:.0f} s headless, '
                '10 Hz, the DDS latency; the same plants as `bench_robustness_dds`\'s first 20 '
                'held-out ones plus 4)')


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--modes', nargs='+', default=list(MODES))
    parser.add_argument('--plants', type=int, default=24, help='plants per set')
    parser.add_argument('--former-reading', action='store_true',
                        help='"late" as the first round read it: 0-2 extra samples')
    parser.add_argument('--oracle', action='store_true',
                        help='only the oracle study (F = the true line) on tuning plants 25-96')
    parser.add_argument('--margins', action='store_true',
                        help='only the PI-loop spectral radius at the corners of the set')
    args = parser.parse_args(argv)
    if args.oracle:
        print(oracle_table())
        return
    if args.margins:
        print('| operator (default, scheduled) | extra samples late | E factor | onset n | '
              'worst spectral radius |\n|---|---:|---:|---:|---:|')
        for name, late, e, n, rho in scheduled_margins(ControllerParameters()):
            print(f'| {name} | {late} | {e:.2f} | {n} | {rho:.3f} |')
        print('\nunscheduled gains (as before any onset is measured):\n')
        print('| mode | extra samples late | loop gain dZ/ds | worst spectral radius |')
        print('|---|---:|---:|---:|')
        for mode in ('operator', 'linearised_pi'):
            p = ControllerParameters(mode=mode)
            kp, ki = ((p.tracking_kp, p.tracking_ki) if mode == 'operator'
                      else (p.linearised_kp, p.linearised_ki))
            for late, gain, rho in margins(kp, ki):
                print(f'| {mode} (kp {kp:g}, ki {ki:g} /s) | {late} | {gain:.2f} | {rho:.3f} |')
        return
    print(tables(measure(args.modes, args.plants, 1 if args.former_reading else 0)))


if __name__ == '__main__':
    start = time.monotonic()
    main()
    print(f'\n({time.monotonic() - start:.0f} s)')
