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

"""Figures of the model: Figure 2 (neo-Hookean vs Hooke) and a Figure 5-like theta(p).

`python benchmarks/figures/model_figures.py --out docs/figures` writes
  fig2_neo_hookean_vs_hooke.png   stress-strain of eq. (1) and Hooke's law, E = 1
  fig5_angle_vs_pressure.png      theta(p): eq. (10), the exact balance of
                                  eqs. (5)-(9), and eq. (10) with a dead zone
  model_exact_deviation.png       how far eq. (10) departs from the exact balance
and, with --table, prints the comparison table of docs/model.md (markdown).
"""

import argparse
import os
import sys

import numpy as np

from actuator_model.bellows import angle_from_pressure, critical_angle_rad, critical_pressure_pa
from actuator_model.exact_balance import (angle_from_pressure_exact, quadratic_angle_rad,
                                          small_strain_coefficients)
from actuator_model.parameters import TABLE1, ActuatorParameters
from actuator_model.rubber import hooke_stress_pa, neo_hookean_stress_pa

#: Dead zone of the illustrative dead-zone curve [Pa]. Not from the paper (Figure 5
#: shows a dead zone but the paper gives no number); fit one with `fit_model`.
ILLUSTRATIVE_DEAD_ZONE_PA = 2000.0

FIGURE_FILES = ('fig2_neo_hookean_vs_hooke.png', 'fig5_angle_vs_pressure.png',
                'model_exact_deviation.png')


def _pyplot():
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    return plt


def figure2(path, max_strain=2.0):
    """Stress [Pa, E = 1] vs strain for the neo-Hookean law (1) and Hooke's law."""
    plt = _pyplot()
    strain = np.linspace(0.0, max_strain, 401)
    fig, ax = plt.subplots(figsize=(5.5, 4.0), dpi=120)
    ax.plot(strain, neo_hookean_stress_pa(strain, 1.0), label='neo-Hookean, eq. (1)')
    ax.plot(strain, hooke_stress_pa(strain, 1.0), '--', label=r"Hooke, $\sigma = E\varepsilon$")
    ax.set_xlabel(r'strain $\varepsilon$ [-]')
    ax.set_ylabel(r'stress $\sigma$ [Pa] with $E$ = 1 Pa')
    ax.set_title('Figure 2: neo-Hookean vs Hooke (E = 1)')
    ax.set_xlim(0.0, max_strain)
    ax.set_ylim(bottom=0.0)
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _curves(params, pressures_pa):
    p_crit = critical_pressure_pa(params)
    inside = pressures_pa <= p_crit
    closed = np.full(pressures_pa.shape, np.nan)
    closed[inside] = angle_from_pressure(pressures_pa[inside], params)
    exact = angle_from_pressure_exact(pressures_pa, params, normalisation='paper')
    literal = angle_from_pressure_exact(pressures_pa, params, normalisation='literal')
    consistent = quadratic_angle_rad(
        pressures_pa, small_strain_coefficients(params, 'paper', 'consistent'), params.n_bellows)
    return closed, exact, literal, consistent


def figure5(path, params: ActuatorParameters = TABLE1, dead_zone_pa=ILLUSTRATIVE_DEAD_ZONE_PA):
    """Figure 5-like: theta [rad] vs p [kPa]: eq. (10), exact balance, dead-zone variant."""
    plt = _pyplot()
    params = params.replace(dead_zone_pa=0.0)  # the dead zone is the separate curve
    p_crit = critical_pressure_pa(params)
    # Include both ends of the closed form's range exactly: its slope is infinite there.
    near_end = p_crit * (1.0 - np.geomspace(1e-6, 0.05, 40))
    pressures = np.unique(np.concatenate([np.linspace(0.0, 1.4 * p_crit, 281), near_end,
                                          dead_zone_pa + near_end,
                                          [p_crit, dead_zone_pa + p_crit]]))
    closed, exact, literal, consistent = _curves(params, pressures)
    dead = params.replace(dead_zone_pa=dead_zone_pa)
    dead_inside = pressures <= dead_zone_pa + p_crit
    closed_dead = np.full(pressures.shape, np.nan)
    closed_dead[dead_inside] = angle_from_pressure(pressures[dead_inside], dead)
    kpa = pressures / 1e3
    fig, ax = plt.subplots(figsize=(6.5, 4.6), dpi=120)
    ax.plot(kpa, closed, lw=2, label='eq. (10), no dead zone')
    ax.plot(kpa, exact, lw=2, label='exact balance, eqs. (5)-(9) (paper normalisation)')
    ax.plot(kpa, consistent, ':', color='C2',
            label='consistent 2nd-order expansion of the exact balance')
    ax.plot(kpa, closed_dead, '--', color='C3',
            label=f'eq. (10) with dead zone p_dead = {dead_zone_pa / 1e3:g} kPa (illustrative)')
    ax.plot(kpa, literal, '-.', color='C4', label='exact balance, eqs. (5)-(9) read literally')
    ax.plot([p_crit / 1e3], [critical_angle_rad(params)], 'o', color='C0')
    label = (f'p_crit = {p_crit:.0f} Pa\n' r'$\theta_{crit}$'
             f' = {critical_angle_rad(params):.3f} rad')
    ax.annotate(label,
                (p_crit / 1e3, critical_angle_rad(params)), textcoords='offset points',
                xytext=(6, 14), fontsize=8)
    ax.axvline(p_crit / 1e3, color='0.6', lw=0.8)
    ax.set_xlabel('pressure p [kPa]')
    ax.set_ylabel(r'bending angle $\theta$ [rad]')
    ax.set_title('Figure 5-like: model angle vs pressure')
    ax.set_xlim(0.0, kpa[-1])
    ax.set_ylim(0.0, 1.4 * critical_angle_rad(params))
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7.5, loc='upper left')
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def figure_deviation(path, params: ActuatorParameters = TABLE1):
    """Relative departure of eq. (10) from the exact balance over 0 < p <= p_crit."""
    plt = _pyplot()
    p_crit = critical_pressure_pa(params)
    pressures = np.linspace(p_crit / 400, p_crit, 400)
    closed, exact, _, consistent = _curves(params, pressures)
    fig, ax = plt.subplots(figsize=(6.0, 4.0), dpi=120)
    ax.plot(pressures / 1e3, 100 * (closed - exact) / exact, lw=2,
            label='eq. (10) vs exact balance')
    ax.plot(pressures / 1e3, 100 * (consistent - exact) / exact, ':',
            label='consistent 2nd-order expansion vs exact balance')
    ax.set_xlabel('pressure p [kPa]')
    ax.set_ylabel(r'$(\theta_{model} - \theta_{exact}) / \theta_{exact}$ [%]')
    ax.set_title('Departure from the exact moment balance (paper normalisation)')
    ax.set_xlim(0.0, p_crit / 1e3)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def comparison_table(params: ActuatorParameters = TABLE1,
                     fractions=(0.01, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 1.0)):
    """Markdown table of theta from eq. (10) and the exact balance at p = fraction * p_crit."""
    p_crit = critical_pressure_pa(params)
    pressures = np.array(fractions) * p_crit
    closed, exact, literal, consistent = _curves(params, pressures)
    lines = ['| p [Pa] | p / p_crit | eq. (10) [rad] | exact [rad] | eq. (10) - exact [rad] '
             '| rel. [%] | consistent 2nd order [rad] | literal exact [rad] |',
             '|---:|---:|---:|---:|---:|---:|---:|---:|']
    for p, f, c, e, cons, lit in zip(pressures, fractions, closed, exact, consistent, literal):
        lines.append(f'| {p:.0f} | {f:.2f} | {c:.4f} | {e:.4f} | {c - e:+.4f} | '
                     f'{100 * (c - e) / e:+.2f} | {cons:.4f} | {lit:.4f} |')
    return '\n'.join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog='model_figures',
        description='Write the model figures (PNG): ' + ', '.join(FIGURE_FILES) + '.')
    parser.add_argument('--out', default='.', metavar='DIR',
                        help='output directory (created if missing; default: current directory)')
    parser.add_argument('--params', metavar='YAML', help='actuator parameters (default: Table 1)')
    parser.add_argument('--dead-zone-pa', type=float, default=ILLUSTRATIVE_DEAD_ZONE_PA,
                        help='dead zone of the dead-zone curve [Pa] (default %(default)g, '
                             'illustrative)')
    parser.add_argument('--table', action='store_true',
                        help='also print the eq. (10) vs exact balance table (markdown)')
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    try:
        params = ActuatorParameters.from_yaml(args.params) if args.params else TABLE1
        if args.dead_zone_pa < 0:
            raise ValueError(f'--dead-zone-pa must be >= 0, got {args.dead_zone_pa!r}')
        os.makedirs(args.out, exist_ok=True)
    except (OSError, ValueError) as exc:
        print(f'model_figures: error: {exc}', file=sys.stderr)
        return 1
    paths = [os.path.join(args.out, name) for name in FIGURE_FILES]
    figure2(paths[0])
    figure5(paths[1], params, args.dead_zone_pa)
    figure_deviation(paths[2], params)
    for path in paths:
        print(f'wrote {path}')
    if args.table:
        print(comparison_table(params))
    return 0


if __name__ == '__main__':
    sys.exit(main())
