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

"""Tune a controller mode's design parameters on the TUNING set (never the held-out one).

    python benchmarks/tune_robust.py --mode operator --budget 80 [--workers 2]

The tuning rule (docs/controller.md, section 0): fewest failing plants
(a plant fails when a staircase step settles later than 1.5 s or overshoots
by more than 5 %), then the smallest median worst-step settling, then the
smallest worst overshoot. The rule's key is lexicographic and piecewise
constant, so instead of a gradient or simplex method (tried first: Nelder-
Mead with bounds on a smooth surrogate stalled at its start on the step
function) the optimiser is a deterministic compass (pattern) search on the
key itself, from the current defaults, within bounds:

    for every parameter in turn: try x + step and x - step (clipped to the
    bounds, integers rounded); keep the first that improves the key;
    after a sweep with no improvement halve every step; stop when the
    budget of evaluations is spent or every step is below its resolution.

Deterministic (the plants and their noise are seeded, the search has no
random draw). --method de first runs scipy.optimize.differential_evolution
(fixed seed, a bounded number of generations) on the scalar form of the key,
    J = failed + 0.9 min(median, 4.5 s) / 4.5 s + 0.09 min(worst overshoot, 1)
(lexicographic while the median stays below 4.5 s), then the compass search
from its best point. Every mode is tuned by this same script and rule; its output
(the best point and its figures) is what the parameter defaults carry.
"""

import argparse
import time
from concurrent.futures import ProcessPoolExecutor

from operator_controller import ControllerParameters
from actuator_bringup.plant_set import run_plant, tuning_score
from plant_sim.uncertainty import tuning_set

#: mode -> [(parameter, low, high, first step, integer?)]: the design parameters the rule tunes.
SPACES = {
    'operator': [('tracking_kp', 0.0, 0.6, 0.05, False),
                 ('tracking_ki', 0.2, 4.0, 0.3, False),
                 ('feedforward_gain', 0.5, 1.0, 0.05, False),
                 ('feedforward_offset_pa', -3000.0, 3000.0, 400.0, False),
                 ('reference_model_delay_samples', 0, 8, 1, True),
                 ('reference_model_time_constant_s', 0.0, 0.5, 0.05, False),
                 ('feedforward_time_constant_s', 0.0, 0.5, 0.05, False),
                 ('rest_band_pa', 20.0, 300.0, 40.0, False),
                 ('rest_samples', 2, 12, 2, True),
                 ('dead_time_exponent', 0.0, 2.0, 0.25, False),
                 ('dead_time_kp_exponent', 0.0, 2.0, 0.25, False),
                 ('reference_model_delay_offset_samples', -1, 3, 1, True),
                 ('onset_fraction', 0.02, 0.5, 0.05, False),
                 ('loop_gain_exponent', 0.0, 1.5, 0.25, False)],
    'linearised_pi': [('linearised_kp', 0.0, 1.0, 0.05, False),
                      ('linearised_ki', 0.05, 6.0, 0.3, False),
                      ('linearised_feedforward_gain', 0.0, 1.0, 0.1, False)],
    'pi': [('pi_kp', 0.0, 3000.0, 200.0, False),
           ('pi_ki', 500.0, 20000.0, 1000.0, False)],
}

_CASES = None


def _one(args):
    params, index = args
    return run_plant(params, _CASES[index])


def _init(size):
    global _CASES
    _CASES = tuning_set(size)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--mode', default='operator', choices=sorted(SPACES))
    parser.add_argument('--budget', type=int, default=80, help='evaluations')
    parser.add_argument('--plants', type=int, default=24)
    parser.add_argument('--workers', type=int, default=2)
    parser.add_argument('--x0', nargs='*', type=float, default=None)
    parser.add_argument('--method', choices=('compass', 'de'), default='compass')
    parser.add_argument('--generations', type=int, default=4, help='de: generations')
    parser.add_argument('--popsize', type=int, default=6, help='de: population per dimension')
    parser.add_argument('--set', nargs='*', default=[], metavar='NAME=VALUE',
                        help='fixed parameters besides the tuned ones (true/false for flags)')
    args = parser.parse_args(argv)
    space = SPACES[args.mode]
    base = ControllerParameters(mode=args.mode)
    fixed = {}
    for item in args.set:
        name, value = item.split('=', 1)
        default = getattr(base, name)
        fixed[name] = (value.lower() in ('1', 'true') if isinstance(default, bool)
                       else type(default)(float(value)))
    base = base.replace(**fixed)
    x = list(args.x0) if args.x0 else [getattr(base, name) for name, *_ in space]
    steps = [step for *_n, step, _i in space]
    start = time.monotonic()
    with ProcessPoolExecutor(args.workers, initializer=_init, initargs=(args.plants,)) as pool:
        cache = {}

        def key_of(point):
            values = {}
            for (name, low, high, _s, integer), value in zip(space, point):
                value = min(max(float(value), low), high)
                values[name] = int(round(value)) if integer else round(value, 6)
            token = tuple(sorted(values.items()))
            if token not in cache:
                params = base.replace(**values)
                runs = list(pool.map(_one, [(params, i) for i in range(args.plants)]))
                cache[token] = tuning_score(runs)
            return cache[token], [values[n] for n, *_ in space]

        best, x = key_of(x)
        print(f'start: {best}  {x}', flush=True)
        if args.method == 'de':
            from scipy.optimize import differential_evolution

            def scalar(point):
                nonlocal best, x
                key, values = key_of(point)
                if key < best:
                    best, x = key, values
                    print(f'  [de {len(cache)}] {key[0]} failed, median {key[1]:.3f} s, worst '
                          f'overshoot {100 * key[2]:.1f} %: {values}', flush=True)
                return key[0] + 0.9 * min(key[1], 4.5) / 4.5 + 0.09 * min(key[2], 1.0)

            differential_evolution(scalar, [(low, high) for _n, low, high, _s, _i in space],
                                   seed=19, maxiter=args.generations, popsize=args.popsize,
                                   tol=0.0, polish=False, init='sobol', x0=x)
            args.budget += len(cache)
        while len(cache) < args.budget:
            improved = False
            for i, (name, low, high, _s, integer) in enumerate(space):
                for sign in (1, -1):
                    trial = list(x)
                    trial[i] = min(max(x[i] + sign * steps[i], low), high)
                    if trial[i] == x[i]:
                        continue
                    key, trial = key_of(trial)
                    if key < best:
                        best, x, improved = key, trial, True
                        print(f'  [{len(cache)}] {key[0]} failed, median {key[1]:.3f} s, '
                              f'worst overshoot {100 * key[2]:.1f} %: {name} -> {trial[i]}',
                              flush=True)
                        break
                if len(cache) >= args.budget:
                    break
            if not improved:
                steps = [s / 2 if not space[i][4] else max(1, s // 2) for i, s in enumerate(steps)]
                if all(s < 1e-3 * (space[i][2] - space[i][1]) or (space[i][4] and s == 1
                                                                   and not improved)
                       for i, s in enumerate(steps)):
                    break
    print(f'best after {len(cache)} evaluations ({time.monotonic() - start:.0f} s): '
          f'{best[0]}/{args.plants} failed, median worst settling {best[1]:.3f} s, '
          f'worst overshoot {100 * best[2]:.1f} %')
    print('  ' + ' '.join(f'{n}={v}' for (n, *_), v in zip(space, x)))


if __name__ == '__main__':
    main()
