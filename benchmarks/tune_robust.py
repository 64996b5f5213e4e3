"""Tune a controller mode's design parameters on the TUNING set (never the held-out one).

    python benchmarks/tune_robust.py --mode operator --budget 120

The tuning rule (docs/controller.md, section 0): fewest failing plants
(a plant fails when a staircase step settles later than 1.5 s or overshoots
by more than 5 %), then the smallest median worst-step settling, then the
smallest worst overshoot. The rule's key is a step function, so the
optimiser (scipy.optimize.minimize, Nelder-Mead with bounds, from the
current defaults, a fixed budget of evaluations; deterministic: the plants
and their noise are seeded) minimises a smooth surrogate of it:

    J = failed + mean_i(v_i) + 0.1 median(settling)
    v_i = min(2, max(0, settling_i / 1.5 - 1)) + min(2, max(0, overshoot_i / 0.05 - 1))

(v_i measures how far plant i is from passing; unsettled counts as 2).
The best point by the RULE among all evaluated is printed with its figures.
Every mode is tuned by this same script and rule.
"""

import argparse
import math
import statistics
import time

import numpy as np
from scipy.optimize import minimize

from operator_controller import ControllerParameters
from actuator_bringup.plant_set import OVERSHOOT_LIMIT, SETTLE_LIMIT_S, run_set, tuning_score
from plant_sim.uncertainty import tuning_set

#: mode -> [(parameter, low, high, integer?)]: the design parameters the rule tunes.
SPACES = {
    'operator': [('tracking_kp', 0.0, 0.6, False), ('tracking_ki_per_s', 0.05, 4.0, False),
                 ('feedforward_gain', 0.5, 1.0, False),
                 ('feedforward_offset_pa', -3000.0, 1000.0, False),
                 ('reference_model_delay_samples', 0, 8, True),
                 ('reference_model_time_constant_s', 0.0, 0.5, False)],
    'linearised_pi': [('linearised_kp', 0.0, 1.0, False),
                      ('linearised_ki_per_s', 0.05, 6.0, False),
                      ('linearised_feedforward_gain', 0.0, 1.0, False)],
    'pi': [('pi_kp_pa_per_rad', 0.0, 3000.0, False),
           ('pi_ki_pa_per_rad_s', 500.0, 20000.0, False)],
}


def surrogate(runs) -> float:
    """J of the module doc (smaller is better)."""
    v = []
    for r in runs:
        ts = r.settling_s if math.isfinite(r.settling_s) else 3 * SETTLE_LIMIT_S
        v.append(min(2.0, max(0.0, ts / SETTLE_LIMIT_S - 1.0))
                 + min(2.0, max(0.0, r.overshoot / OVERSHOOT_LIMIT - 1.0)))
    failed = sum(not r.passed for r in runs)
    med = statistics.median(min(r.settling_s, 3 * SETTLE_LIMIT_S) for r in runs)
    return failed + float(np.mean(v)) + 0.1 * med


def params_of(mode, space, x, base):
    values = {}
    for (name, low, high, integer), value in zip(space, x):
        value = min(max(float(value), low), high)
        values[name] = int(round(value)) if integer else value
    return base.replace(mode=mode, **values)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--mode', default='operator', choices=sorted(SPACES))
    parser.add_argument('--budget', type=int, default=120, help='evaluations')
    parser.add_argument('--plants', type=int, default=24)
    parser.add_argument('--x0', nargs='*', type=float, default=None)
    args = parser.parse_args(argv)
    space = SPACES[args.mode]
    base = ControllerParameters(mode=args.mode)
    cases = tuning_set(args.plants)
    x0 = args.x0 or [getattr(base, name) for name, *_ in space]
    best = {}

    def objective(x):
        params = params_of(args.mode, space, x, base)
        runs = run_set(params, cases)
        key = tuning_score(runs)
        j = surrogate(runs)
        if not best or key < best['key']:
            best.update(key=key, x=[getattr(params, n) for n, *_ in space], j=j)
            print(f'  new best {key[0]} failed, median {key[1]:.3f} s, worst overshoot '
                  f'{100 * key[2]:.1f} %: ' + ', '.join(
                      f'{n}={getattr(params, n):.4g}' for n, *_ in space), flush=True)
        return j

    start = time.monotonic()
    bounds = [(low, high) for _n, low, high, _i in space]
    scale = np.array([high - low for low, high in bounds])
    simplex = [np.array(x0, dtype=float)]
    for i in range(len(space)):
        vertex = np.array(x0, dtype=float)
        vertex[i] = min(max(vertex[i] + 0.25 * scale[i] * (1 if vertex[i] < bounds[i][1] - 0.25 * scale[i] else -1),
                            bounds[i][0]), bounds[i][1])
        simplex.append(vertex)
    minimize(objective, x0, method='Nelder-Mead', bounds=bounds,
             options={'maxfev': args.budget, 'initial_simplex': np.array(simplex),
                      'xatol': 1e-3, 'fatol': 1e-3})
    print(f'best ({time.monotonic() - start:.0f} s): failed {best["key"][0]}/{len(cases)}, '
          f'median worst settling {best["key"][1]:.3f} s, worst overshoot '
          f'{100 * best["key"][2]:.1f} %')
    print('  ' + ' '.join(f'{n}={v}' for (n, *_), v in zip(space, best['x'])))


if __name__ == '__main__':
    main()
