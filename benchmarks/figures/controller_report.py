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

"""Report of the headless staircase study on the rig (actuator_bringup.controller_study).

`python benchmarks/figures/controller_report.py --out docs/figures` prints,
for the default operator loop, the same loop on the previous-model
stand-in and the baseline PI, at 10, 30 and 100 Hz and true E x0.8 / x1.0 /
x1.2, the per-step table of the staircase (metric definitions with every
table), the worst steps against the rig's acceptance, and a robustness
sweep of the operator loop; writes staircase_<rate>hz.png. --tune re-runs
the baseline PI's tuning procedure (controller_study.TUNING_RULE) first.
No ROS is started.
"""

import argparse
import math
import pathlib
import sys

from actuator_bringup import controller_study as study
from actuator_bringup.controller_study import DEFINITIONS
from plant_sim.staircase import counted_steps, worst_step

def _cell(row) -> str:
    """Return one step's table cell: settling / overshoot / sse / peak, or why there is none."""
    if not row.reachable:
        return 'unreachable'
    if row.to_rad == row.from_rad:
        return '-'
    settle = 'never' if math.isinf(row.settling_time_s) else f'{row.settling_time_s:.2f} s'
    return (f'{settle} / {100 * row.overshoot_fraction:.1f} % / '
            f'{row.steady_state_error_rad:.3f} / {row.peak_pressure_pa / 1e3:.1f}')


def step_rows_table(runs: dict, requested) -> str:
    """Return a Markdown table: a row per requested step, a column per E (runs = {E: CaseRun})."""
    factors = list(runs)
    lines = ['| step [rad] | ' + ' | '.join(f'E x{f:.1f}: settling / overshoot / sse [rad] / '
                                           f'peak [kPa]' for f in factors) + ' |',
             '|---|' + '---|' * len(factors)]
    for i, (_start, _end, low, high) in enumerate(requested.steps()):
        cells = []
        for f in factors:
            run = runs[f]
            row = run.steps[i]
            if i in run.refused:
                cells.append('refused')
            elif (row.from_rad, row.to_rad) != (low, high):  # after a refused level
                cells.append(f'({row.from_rad:g} -> {row.to_rad:g}) {_cell(row)}')
            else:
                cells.append(_cell(row))
        lines.append(f'| {low:g} -> {high:g} | ' + ' | '.join(cells) + ' |')
    return '\n'.join(lines)


def summary_rows(all_runs: dict) -> list:
    """Return [(case, rate, E, worst settling, worst overshoot, worst sse)] of all_runs."""
    return [(case, rate, f, *worst_step(run.steps)) for (case, rate, f), run in all_runs.items()]


def _plot(all_runs: dict, rate: float, factors, out: pathlib.Path) -> pathlib.Path:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(2, len(study.CASES), figsize=(13.0, 6.0), sharex=True,
                             sharey='row')
    for col, case in enumerate(study.CASES):
        for f in factors:
            run = all_runs[(case, rate, f)]
            res = run.result
            axes[0, col].plot(res.time_s, res.angle_true_rad, label=f'true E x{f:.1f}')
            axes[1, col].step(res.time_s, res.command_pa / 1e3, where='post', label=f'E x{f:.1f}')
        axes[0, col].step(res.time_s, res.reference_rad, 'k--', where='post', lw=1,
                          label='reference')
        axes[0, col].set_title(study.CASE_TITLES[case], fontsize=9)
        axes[1, col].set_xlabel('time [s]')
        axes[0, col].grid(True, alpha=0.3)
        axes[1, col].grid(True, alpha=0.3)
    axes[0, 0].set_ylabel('angle [rad]')
    axes[1, 0].set_ylabel('pressure command [kPa]')
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(f'Staircase, headless, {rate:g} Hz camera, frame -> command latency '
                 f'{study.DEFAULT_COMMAND_LATENCY_S * 1e3:g} ms, noise 0.005 rad', fontsize=10)
    fig.tight_layout()
    path = out / f'staircase_{int(rate)}hz.png'
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


ROBUSTNESS = (
    ('as designed', {}),
    ('latency 0 ms', {'latency_s': 0.0}), ('latency 20 ms', {'latency_s': 0.020}),
    ('regulator lag 0.06 s (rig 0.05)', {'regulator_time_constant_s': 0.06}),
    ('bending 24 rad/s (rig 30)', {'natural_frequency_rad_s': 24.0}),
    ('tube delay 0.03 s (rig 0.02)', {'tube_delay_s': 0.03}),
    ('noise 0.01 rad', {'noise_std_rad': 0.01}), ('seed 2', {'seed': 2}),
    ('true dead zone 1 kPa (nominal 2)', {'true_dead_zone_pa': 1000.0}),
    ('true dead zone 3 kPa (nominal 2)', {'true_dead_zone_pa': 3000.0}),
    ('exact moment balance as true plant', {'static_model': 'exact'}),
)


def robustness_rows(params, rate_hz: float = 10.0, factors=study.E_FACTORS):
    """Return [(label, E factor, worst settling, worst overshoot, worst sse)] for ROBUSTNESS."""
    rows = []
    for label, changes in ROBUSTNESS:
        for f in factors:
            run = study.run_case(params, f, rate_hz, **changes)
            rows.append((label, f, *worst_step(run.steps)))
    return rows


def _worst(value, unit):
    return 'never' if math.isinf(value) else f'{value:.2f}{unit}'


def main(argv=None):
    """Print the report and write the figures; return the exit status."""
    parser = argparse.ArgumentParser(prog='controller_report',
                                     description=__doc__.splitlines()[0])
    parser.add_argument('--out', default='.', help='output directory for the PNG files')
    parser.add_argument('--rates', type=float, nargs='+', default=list(study.RATES_HZ),
                        help='camera rates [Hz] (default 10 30 100)')
    parser.add_argument('--factors', type=float, nargs='+', default=list(study.E_FACTORS),
                        help='true E / nominal E (default 0.8 1.0 1.2)')
    parser.add_argument('--dwell', type=float, default=study.DWELL_S,
                        help=f'time per staircase level [s] (default {study.DWELL_S:g})')
    parser.add_argument('--tune', action='store_true',
                        help="re-run the baseline PI's tuning procedure first")
    parser.add_argument('--no-robustness', action='store_true', help='skip the robustness sweep')
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.tune:
        print(f'Tuning procedure: {study.TUNING_RULE}.\n')
        for case in study.TUNING_GRIDS:
            best, figures, points = study.tune(case)
            print(f'{case}: {len(points)} grid points, chosen {best}: worst settling '
                  f'{_worst(figures[0], " s")}, overshoot {100 * figures[1]:.1f} %, '
                  f'sse {figures[2]:.4f} rad, unsettled steps {figures[3]}')
        print()
    factors, dwell = args.factors, args.dwell
    requested = study.nominal_schedule(dwell)
    print(f'Staircase {study.levels_label()} rad (max = {requested.levels_rad[5]:g} rad), '
          f'{dwell:g} s per level; plant_sim defaults, dead zone 2 kPa, noise '
          f'{study.NOISE_STD_RAD:g} rad, seed {study.SEED}, latency '
          f'{study.DEFAULT_COMMAND_LATENCY_S * 1e3:g} ms.\n{DEFINITIONS}\n')
    all_runs = {}
    for rate in args.rates:
        for case, params in study.CASES.items():
            runs = {f: study.run_case(params, f, rate, dwell_s=dwell) for f in factors}
            all_runs.update({(case, rate, f): run for f, run in runs.items()})
            print(f'### {study.CASE_TITLES[case]}, {rate:g} Hz\n')
            print(step_rows_table(runs, requested))
            print()
        print(f'wrote {_plot(all_runs, rate, factors, out)}\n')
    print('| controller | rate [Hz] | E | worst settling | worst overshoot [%] | worst sse [rad] '
          '| settling / PI\'s | meets the rig\'s acceptance |')
    print('|---|---:|---:|---:|---:|---:|---:|---|')
    for case, rate, f, settle, over, sse in summary_rows(all_runs):
        pi = worst_step(all_runs[('pi', rate, f)].steps)[0]
        ratio = settle / pi if math.isfinite(settle) and math.isfinite(pi) else math.nan
        limit = study.ACCEPT_SETTLING_S.get(rate, 1.0)
        ok = settle <= limit and over <= study.ACCEPT_OVERSHOOT and sse <= study.ACCEPT_SSE_RAD
        steps = len(counted_steps(all_runs[(case, rate, f)].steps))
        print(f'| {case} | {rate:g} | x{f:.1f} | {_worst(settle, " s")} | {100 * over:.1f} | '
              f'{sse:.4f} | {ratio:.2f} | {"yes" if ok else "no"} ({steps} steps, '
              f'<= {limit:g} s) |')
    if not args.no_robustness:
        print('\nRobustness of the operator loop, 10 Hz (worst over the counted steps):\n')
        print('| condition | E | worst settling | worst overshoot [%] | worst sse [rad] |')
        print('|---|---:|---:|---:|---:|')
        for label, f, settle, over, sse in robustness_rows(study.CASES['operator'],
                                                           factors=factors):
            print(f'| {label} | x{f:.1f} | {_worst(settle, " s")} | {100 * over:.1f} | '
                  f'{sse:.4f} |')
    return 0


if __name__ == '__main__':
    sys.exit(main())
