"""Robustness of every controller mode on the declared uncertainty set, headless.

The plants of plant_sim.uncertainty (TUNING set: what the defaults were tuned
on; HELD-OUT set: never used for tuning, fixed seeds), each running the
staircase with a fresh controller (actuator_bringup.plant_set.run_plant:
10 Hz, the DDS frame -> command latency, the plant's late samples and
jitter). Prints, per mode and set, the fraction of plants whose every step
settles within 1.5 s with overshoot <= 5 %, the median and worst of the
per-plant worst settling, and the project's rig at E x0.8/1.0/1.2 against
1.0 s / 5 %. About 2-4 minutes on 2 cores.

The DDS counterpart (a fresh controller process per plant over DDS) is NOT
implemented here: the declared set's "angle d samples late" and jitter have
no DDS node to produce them yet (see docs/BENCHMARKS.md).
"""

import argparse
import math
import time

from operator_controller import ControllerParameters
from actuator_bringup.plant_set import run_set, summarise
from plant_sim.uncertainty import held_out_set, nominal, tuning_set

MODES = ('operator', 'linearised_pi', 'inverse_adaptive', 'pi')
RIG_E = (0.8, 1.0, 1.2)


def _fmt(value):
    return 'never' if not math.isfinite(value) else f'{value:.2f}'


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--modes', nargs='+', default=list(MODES))
    parser.add_argument('--plants', type=int, default=24, help='plants per set')
    args = parser.parse_args(argv)
    print('| mode | set | passed | median worst settling [s] | worst settling [s] | '
          'median worst overshoot [%] | worst overshoot [%] |')
    print('|---|---|---:|---:|---:|---:|---:|')
    rig_lines = []
    for mode in args.modes:
        params = ControllerParameters(mode=mode)
        for name, cases in (('tuning', tuning_set(args.plants)),
                            ('held-out', held_out_set(args.plants))):
            s = summarise(run_set(params, cases))
            print(f'| {mode} | {name} | {s.passed}/{s.plants} ({100 * s.fraction:.0f} %) | '
                  f'{_fmt(s.median_settling_s)} | {_fmt(s.worst_settling_s)} | '
                  f'{100 * s.median_overshoot:.1f} | {100 * s.worst_overshoot:.1f} |', flush=True)
        rig = run_set(params, [nominal().replace(e_factor=e) for e in RIG_E])
        rig_lines.append(f'| {mode} | ' + ' | '.join(
            f'{_fmt(r.settling_s)} s / {100 * r.overshoot:.1f} %' for r in rig) + ' |')
    print('\n| mode | rig E x0.8 | rig E x1.0 | rig E x1.2 |\n|---|---|---|---|')
    print('\n'.join(rig_lines))


if __name__ == '__main__':
    start = time.monotonic()
    main()
    print(f'\n({time.monotonic() - start:.0f} s)')
