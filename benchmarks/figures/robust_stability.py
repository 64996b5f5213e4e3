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

"""Figure 14 with real model error, for the operators that run (eqs. 15-16; no ROS).

`python benchmarks/figures/robust_stability.py --out docs/figures` evaluates
the robust-stability condition of the paper, ||A(N + dN) - A N||_Lip < 1
(eq. 15, with the Lipschitz norm of eq. 16), for the operators that RUN in
each loop; the design model is eq. (10) with Table 1 and p_dead = 2 kPa, and
the TRUE plant differs from it (E x0.6-1.4, dead zones 0-4 kPa, the exact
moment balance), so dN != 0:

(a) model based, eq. (15) over the operating range: the default loop (mode
    operator) runs A = 0, B = D^-1, so Q = A(N + dN) - A N is identically 0
    and the norm is 0 for every true plant: eq. (15) holds for every dN and
    says nothing about that loop. Beside it, the paper loop (mode
    paper_loop: A of eq. 20, K scheduled at the reference, k_ratio 0.6);
    inf (drawn at the top) where the true plant reaches its critical
    pressure inside the range;
(b) the condition the default loop's stability rests on instead: the
    spectral radius of its linearised sampled PI loop
    (operator_controller.stability.pi_loop_spectral_radius, the default
    tracking_kp and tracking_ki, loop gain E_nominal / E_true) on the rig
    and at the worst corner of the declared lag, tube delay and bending, per
    number of samples the angle comes late; < 1: locally stable;
(c) from records, like the paper's Fig. 14: headless ramps (the exact
    balance as the true plant, E x0.8 / x1.0 / x1.2), chamber pressure and
    true angle -> the running estimate of eq. (15) with the operators that
    ran in each run (the default loop: 0 by construction; the paper loop:
    its own A). A record visits only some pairs of operating points, so its
    value is a LOWER bound of the norm: >= 1 shows that eq. (15) fails,
    < 1 cannot show that it holds.
"""

import argparse
import itertools
import pathlib
import sys
import warnings

import numpy as np

from actuator_bringup.controller_study import NOMINAL
from actuator_model.rig import NOMINAL_DEAD_ZONE_PA
from operator_controller import (ControllerParameters, LagModel, OperatorLoopController,
                                 Operators, deadbeat_k_m2_per_pa, make_controller)
from operator_controller.robust import (lipschitz_for_plant, lipschitz_from_signals,
                                        lipschitz_norm, operating_w_grid, perturbed_factor_rad)
from operator_controller.stability import pi_loop_spectral_radius
from plant_sim import uncertainty

DEAD_ZONES_PA = (0.0, 1000.0, 2000.0, 3000.0, 4000.0)
K_RATIO = 0.6   # the paper loop's scheduled K (PaperLoopController default)
RIG_LATENCY_S = 0.009   # the DDS frame -> command latency (plant_sim.closed_loop)
FIGURE_FILES = ('fig14_robust_model.png', 'fig14_robust_signals.png')


def true_plant(e_factor: float, dead_zone_pa: float = NOMINAL_DEAD_ZONE_PA):
    """Return the nominal actuator with E x e_factor and the given true dead zone [Pa]."""
    return NOMINAL.replace(youngs_modulus_pa=e_factor * NOMINAL.youngs_modulus_pa,
                           dead_zone_pa=dead_zone_pa)


def exact_angle_function(actuator):
    """Return p [Pa] -> angle [rad] of the exact moment balance (plant_sim's table)."""
    from plant_sim.dynamics import exact_static_table
    table = exact_static_table(actuator.replace(dead_zone_pa=0.0))
    grid = np.arange(len(table.angles_rad)) * table.step_pa
    angles = np.asarray(table.angles_rad)

    def angle(pressure_pa):
        p_eff = np.maximum(np.asarray(pressure_pa, dtype=float) - actuator.dead_zone_pa, 0.0)
        return np.interp(p_eff, grid, angles)
    return angle


def truths():
    """Return {label: function E factor -> true plant (ActuatorParameters or callable)}."""
    out = {f'eq. (10), true dead zone {dz / 1e3:g} kPa': (lambda f, dz=dz: true_plant(f, dz))
           for dz in DEAD_ZONES_PA}
    out['exact balance, true dead zone 2 kPa'] = lambda f: exact_angle_function(true_plant(f))
    return out


def default_loop_norm(true, angle_range_rad) -> float:
    """Return eq. (15) for the default loop's own operators: Q = A((N + dN)(w)) - A(N(w)).

    A is OperatorLoopController.a_op (0 for every angle), N and D those of
    eqs. 17-18 on the nominal model; the norm of eq. (16) over the grid.
    """
    loop = OperatorLoopController(ControllerParameters(actuator=NOMINAL))
    ops = loop.operators
    w = operating_w_grid(ops, angle_range_rad, 201)
    q = [loop.a_op(y) - loop.a_op(n) for y, n in zip(perturbed_factor_rad(ops, true, w),
                                                      ops.n_op(w))]
    return lipschitz_norm(q, w, pairs=0)


def model_curves(factors, reference_rad: float, max_angle_rad: float):
    """Return the paper loop's operators and {label: (default loop, paper loop)} norms."""
    ops = Operators(NOMINAL, K_RATIO * deadbeat_k_m2_per_pa(NOMINAL, reference_rad))
    curves = {}
    for label, make in truths().items():
        default = np.array([default_loop_norm(make(f), (0.0, max_angle_rad)) for f in factors])
        paper = np.array([lipschitz_for_plant(ops, make(f), (0.0, max_angle_rad))
                          for f in factors])
        curves[label] = (default, paper)
    return ops, curves


def pi_loop_radii(factors) -> dict:
    """Return {label: spectral radii over factors} of the default loop's PI (module doc, b)."""
    p = ControllerParameters()
    corners = list(itertools.product(
        uncertainty.REGULATOR_LAG_RANGE_S, uncertainty.TUBE_DELAY_RANGE_S,
        uncertainty.NATURAL_FREQUENCY_RANGE_RAD_S, uncertainty.DAMPING_RANGE))

    def radius(f, lag, late):
        return pi_loop_spectral_radius(p.tracking_kp, p.tracking_ki, p.sample_period_s,
                                       1.0 / f, lag, RIG_LATENCY_S, late)
    out = {'rig (plant_sim defaults), on time': [radius(f, LagModel(), 0) for f in factors]}
    for late in range(0, uncertainty.LATE_SAMPLES_RANGE[1] + 1):
        out[f'worst corner of the declared dynamics, {late} extra samples late'] = [
            max(radius(f, LagModel(*corner), late) for corner in corners) for f in factors]
    return {label: np.array(values) for label, values in out.items()}


def signal_runs(reference_rad: float, ramp_s: float = 8.0, duration_s: float = 10.0):
    """Return {(mode, E factor): (time_s, running estimate, final estimate)} from headless ramps.

    The exact balance is the true plant; the estimate uses the operators
    that ran: A = 0 for the default loop, the paper loop's own A (its K in
    force at the end of the run) for mode paper_loop.
    """
    from plant_sim.closed_loop import run_closed_loop
    from plant_sim.dynamics import PlantParameters, PlantSimulator
    out = {}
    for mode, f in itertools.product(('operator', 'paper_loop'), (0.8, 1.0, 1.2)):
        plant = PlantSimulator(PlantParameters(actuator=true_plant(f), static_model='exact',
                                               noise_std_rad=0.005, seed=1))
        controller = make_controller(ControllerParameters(mode=mode, actuator=NOMINAL))
        top = controller.params.max_reference_rad
        with warnings.catch_warnings():
            warnings.simplefilter('ignore')
            res = run_closed_loop(plant, controller,
                                  lambda t: min(top, reference_rad * min(1.0, t / ramp_s)),
                                  duration_s)
        if mode == 'operator':   # A = 0: Q_k = A(y_k) - A(N(w_k)) = 0 for every sample
            running = np.where(res.pressure_pa > NOMINAL.dead_zone_pa, 0.0, np.nan)
            out[(mode, f)] = (res.time_s, running, float(np.nanmax(running, initial=0.0)))
        else:
            est = lipschitz_from_signals(res.pressure_pa, res.angle_true_rad,
                                         controller.operators)
            out[(mode, f)] = (res.time_s, est.running_norm, est.norm)
    return out


def _cell(value):
    return 'unbounded' if not np.isfinite(value) else f'{value:.3g}'


def _table(title, columns, rows, first='true plant') -> str:
    lines = [f'\n{title}\n', f'| {first} | ' + ' | '.join(columns) + ' |',
             '|---|' + '---:|' * len(columns)]
    lines += [f'| {label} | ' + ' | '.join(_cell(v) for v in values) + ' |'
              for label, values in rows]
    return '\n'.join(lines)


def main(argv=None):
    """Print the tables and write the figures; return the exit status."""
    parser = argparse.ArgumentParser(prog='robust_stability', description=__doc__.splitlines()[0])
    parser.add_argument('--out', default='.', help='output directory for the PNG files')
    parser.add_argument('--reference', type=float, default=3.0,
                        help='reference [rad] (the paper loop\'s K scheduled there; ramp target '
                             'of panel c)')
    parser.add_argument('--max-angle', type=float, default=3.0,
                        help='upper end of the operating angle range [rad]')
    parser.add_argument('--e-points', type=int, default=9,
                        help='true E factors from 0.6 to 1.4 (default 9)')
    parser.add_argument('--duration', type=float, default=10.0,
                        help='length of the headless ramps of panel c [s] (ramp: 0.8 of it)')
    parser.add_argument('--no-signals', action='store_true', help='skip panel (c)')
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    if args.e_points < 2 or args.duration <= 0.0:
        print('need --e-points >= 2 and --duration > 0', file=sys.stderr)
        return 1
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    factors = np.linspace(*uncertainty.E_FACTOR_RANGE, args.e_points)
    columns = [f'E x{f:.2g}' for f in factors]
    ops, curves = model_curves(factors, args.reference, args.max_angle)
    radii = pi_loop_radii(factors)
    print(f'design model: eq. (10), Table 1, p_dead 2 kPa; angles 0-{args.max_angle:g} rad; '
          f'paper loop K = {ops.k_m2_per_pa:.4g} m^2/Pa (k_ratio {K_RATIO:g} at '
          f'r = {args.reference:g} rad)')
    print(_table('eq. (15), default loop (mode operator, A = 0): ||A(N+dN) - AN||_Lip',
                 columns, [(label, v[0]) for label, v in curves.items()]))
    print(_table('eq. (15), paper loop (mode paper_loop, A of eq. 20), for comparison',
                 columns, [(label, v[1]) for label, v in curves.items()]))
    print(_table('default loop: spectral radius of the linearised sampled PI loop (< 1: locally '
                 f'stable; latency {RIG_LATENCY_S * 1e3:g} ms)', columns, radii.items(),
                 'plant dynamics'))
    fig, axes = plt.subplots(1, 2, figsize=(11.0, 4.2))
    ax = axes[0]
    for label, (_default, paper) in curves.items():
        shown = np.where(np.isfinite(paper), paper, 2e2)
        ax.semilogy(factors, np.maximum(shown, 1e-3), marker='.', label=f'true: {label}')
    ax.axhline(1.0, color='k', ls='--', lw=1, label='bound 1 (eq. 15)')
    ax.text(0.02, 0.03, 'default loop (A = 0): 0 for every true plant', fontsize=8,
            transform=ax.transAxes)
    ax.set_ylim(1e-3, 3e2)
    ax.set_ylabel('norm (unbounded drawn at 200)')
    ax.set_title('(a) eq. (15) model based; paper loop (A of eq. 20, k_ratio 0.6)', fontsize=9)
    ax.legend(fontsize=6)
    ax = axes[1]
    for label, values in radii.items():
        ax.plot(factors, values, marker='.', label=label)
    ax.axhline(1.0, color='k', ls='--', lw=1, label='1: stability limit')
    ax.set_ylabel('spectral radius')
    ax.set_title('(b) default loop: its PI loop on the plant seen in Z (E, lag, delay)',
                 fontsize=9)
    ax.legend(fontsize=6)
    for ax in axes:
        ax.set_xlabel('true E / nominal E')
        ax.grid(True, which='both', alpha=0.3)
    fig.suptitle('Design model eq. (10), Table 1, p_dead 2 kPa; true plants as labelled',
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(out / FIGURE_FILES[0], dpi=110)
    plt.close(fig)
    if not args.no_signals:
        runs = signal_runs(args.reference, 0.8 * args.duration, args.duration)
        fig, ax = plt.subplots(figsize=(6.4, 4.2))
        print()
        for (mode, f), (t, running, norm) in runs.items():
            ax.plot(t, running, ls='-' if mode == 'paper_loop' else ':',
                    label=f'{mode}, true exact balance E x{f:.1f} (final {norm:.3g})')
            print(f'from records, mode {mode}, true plant exact balance E x{f:.1f}: running '
                  f'estimate {norm:.3g} (a lower bound of the norm over the pairs visited)')
        ax.axhline(1.0, color='k', ls='--', lw=1)
        ax.set_xlabel('time [s]')
        ax.set_ylabel('running Lipschitz estimate, eq. (15)')
        ax.set_title('(c) Eq. (15) from recorded pressure and angle, operators that ran\n'
                     'a lower bound: >= 1 shows eq. 15 fails, < 1 cannot show it holds',
                     fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(out / FIGURE_FILES[1], dpi=110)
        plt.close(fig)
    print(f'wrote {out}/fig14_robust_*.png')
    return 0


if __name__ == '__main__':
    sys.exit(main())
