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

"""`ros2 run actuator_bringup robust_stability --out DIR`: Figure 14 with real model error.

The design model is eq. (10) with Table 1 and p_dead = 2 kPa; the TRUE plant
differs from it, so dN != 0:

(a) eq. (15), model based, ||A(N + dN) - A N||_Lip for the operators of the
    paper's inner loop (K scheduled at the reference, k_ratio 0.6), against
    the true E (x0.8 ... x1.2), for true plants by eq. (10) with dead zones
    0-3 kPa and by the exact moment balance (actuator_model.exact_balance,
    2 kPa); inf (plotted at the top) where the true plant reaches its
    critical pressure inside the range (an infinite slope: no finite norm);
(b) the counterpart for the loop that ships (A = 0, the estimate of g, b):
    max/min - 1 of the true plant's slopes in the design model's effective
    pressure (operator_controller.robust.slope_spread_for_plant), < 1 for
    the estimate to contract;
(c) from recorded signals, like the paper's Fig. 14: headless runs of the
    shipped controller (slow ramp to the reference, the exact balance as
    the true plant, E x0.8 / x1.0 / x1.2), chamber pressure and true angle
    -> the running estimate of (15) with the paper loop's operators.
Every panel names the true plant. No ROS is started.
"""

import argparse
import pathlib
import sys
import warnings

import numpy as np

from actuator_bringup.controller_study import NOMINAL
from actuator_model.rig import NOMINAL_DEAD_ZONE_PA
from operator_controller import (BellowsModel, ControllerParameters, InverseAdaptiveController,
                                 Operators, deadbeat_k_m2_per_pa)
from operator_controller.robust import (lipschitz_for_plant, lipschitz_from_signals,
                                        slope_spread_for_plant)

E_FACTORS = np.linspace(0.8, 1.2, 21)
SHOWN = (0.8, 0.9, 1.0, 1.1, 1.2)
DEAD_ZONES_PA = (0.0, 1000.0, 2000.0, 3000.0)
K_RATIO = 0.6  # the paper loop's scheduled K (PaperLoopController default)


def true_plant(e_factor: float, dead_zone_pa: float = NOMINAL_DEAD_ZONE_PA):
    return NOMINAL.replace(youngs_modulus_pa=e_factor * NOMINAL.youngs_modulus_pa,
                           dead_zone_pa=dead_zone_pa)


def exact_angle_function(actuator):
    """Map p [Pa] -> angle [rad] of the exact moment balance (plant_sim's table, held at 2 pi)."""
    from plant_sim.dynamics import exact_static_table
    table = exact_static_table(actuator.replace(dead_zone_pa=0.0))
    grid = np.arange(len(table.angles_rad)) * table.step_pa
    angles = np.asarray(table.angles_rad)

    def angle(pressure_pa):
        p_eff = np.maximum(np.asarray(pressure_pa, dtype=float) - actuator.dead_zone_pa, 0.0)
        return np.interp(p_eff, grid, angles)
    return angle


def truths():
    """{label: function E factor -> true plant (ActuatorParameters or callable)}."""
    out = {f'eq. (10), true dead zone {dz / 1e3:g} kPa': (lambda f, dz=dz: true_plant(f, dz))
           for dz in DEAD_ZONES_PA}
    out['exact balance, true dead zone 2 kPa'] = lambda f: exact_angle_function(true_plant(f))
    return out


def model_curves(reference_rad: float, max_angle_rad: float):
    """{label: (eq. 15 norms, shipped-loop spread from rest, once learnt)} over E_FACTORS."""
    ops = Operators(NOMINAL, K_RATIO * deadbeat_k_m2_per_pa(NOMINAL, reference_rad))
    model = BellowsModel(NOMINAL)
    p_max = ControllerParameters(actuator=NOMINAL).max_pressure_pa
    curves = {}
    for label, make in truths().items():
        paper = np.array([lipschitz_for_plant(ops, make(f), (0.0, max_angle_rad))
                          for f in E_FACTORS])
        shipped = np.array([slope_spread_for_plant(model, make(f), p_max, (0.5, max_angle_rad))
                            for f in E_FACTORS])
        learnt = np.array([slope_spread_for_plant(model, make(f), p_max, (0.5, max_angle_rad),
                                                  prior_g=None) for f in E_FACTORS])
        curves[label] = (paper, shipped, learnt)
    return ops, curves


def signal_runs(ops: Operators, reference_rad: float, ramp_s: float = 8.0,
                duration_s: float = 10.0):
    """{E factor: (time_s, running estimate, final estimate)} with the exact balance as truth."""
    from plant_sim.closed_loop import run_closed_loop
    from plant_sim.dynamics import PlantParameters, PlantSimulator
    out = {}
    for f in (0.8, 1.0, 1.2):
        plant = PlantSimulator(PlantParameters(actuator=true_plant(f), static_model='exact',
                                               noise_std_rad=0.005, seed=1))
        controller = InverseAdaptiveController(ControllerParameters(mode='inverse_adaptive',
                                                                   actuator=NOMINAL))
        top = controller.params.max_reference_rad
        with warnings.catch_warnings():
            warnings.simplefilter('ignore')
            res = run_closed_loop(plant, controller,
                                  lambda t: min(top, reference_rad * min(1.0, t / ramp_s)),
                                  duration_s)
        est = lipschitz_from_signals(res.pressure_pa, res.angle_true_rad, ops)
        out[f] = (res.time_s, est.running_norm, est.norm)
    return out


def _cell(value):
    return 'unbounded' if not np.isfinite(value) else f'{value:.3g}'


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog='ros2 run actuator_bringup robust_stability',
        description='Figure 14 with real model error: eq. (15) for the paper loop and its '
                    'counterpart for the shipped controller, true E x0.8-1.2, true dead zones '
                    '0-3 kPa and the exact moment balance as the true plant.')
    parser.add_argument('--out', default='.', help='output directory for the PNG files')
    parser.add_argument('--reference', type=float, default=3.0,
                        help='reference [rad] (K scheduled there; ramp target of panel c)')
    parser.add_argument('--max-angle', type=float, default=3.0,
                        help='upper end of the operating angle range [rad]')
    parser.add_argument('--no-signals', action='store_true', help='skip panel (c)')
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    ops, curves = model_curves(args.reference, args.max_angle)
    print(f'design model: eq. (10), Table 1, p_dead 2 kPa; paper loop K = {ops.k_m2_per_pa:.4g} '
          f'm^2/Pa (k_ratio {K_RATIO:g} at r = {args.reference:g} rad); angles 0-'
          f'{args.max_angle:g} rad')
    pick = [int(np.argmin(np.abs(E_FACTORS - f))) for f in SHOWN]
    for title, index in (('eq. (15), paper loop: ||A(N+dN) - AN||_Lip', 0),
                         ('shipped loop: slope spread max/min - 1 with the prior (first step '
                          'from rest); < 1: the estimate contracts', 1),
                         ('shipped loop: slope spread once the first level is learnt', 2)):
        print(f'\n{title}\n\n| true plant | ' + ' | '.join(f'E x{f:.1f}' for f in SHOWN) + ' |')
        print('|---|' + '---:|' * len(SHOWN))
        for label, values in curves.items():
            print(f'| {label} | ' + ' | '.join(_cell(values[index][i]) for i in pick) + ' |')
    fig, axes = plt.subplots(1, 2, figsize=(11.0, 4.2), sharey=True)
    for ax, index, title in ((axes[0], 0, '(a) eq. (15), paper loop (A of eq. 20, k_ratio 0.6)'),
                             (axes[1], 1, '(b) shipped loop (A = 0): slope spread max/min - 1, '
                                          'with the prior')):
        for label, values in curves.items():
            shown = np.where(np.isfinite(values[index]), values[index], 2e2)
            ax.semilogy(E_FACTORS, np.maximum(shown, 1e-3), marker='.', label=f'true: {label}')
        ax.axhline(1.0, color='k', ls='--', lw=1, label='bound 1 (eq. 15)')
        ax.set_xlabel('true E / nominal E')
        ax.set_title(title, fontsize=9)
        ax.grid(True, which='both', alpha=0.3)
        ax.set_ylim(1e-3, 3e2)
    axes[0].set_ylabel('norm (unbounded plotted at 200)')
    axes[1].legend(fontsize=7)
    fig.suptitle('Design model eq. (10), Table 1, p_dead 2 kPa; true plants as labelled',
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(out / 'fig14_robust_model.png', dpi=110)
    plt.close(fig)
    if not args.no_signals:
        runs = signal_runs(ops, args.reference)
        fig, ax = plt.subplots(figsize=(6.4, 4.2))
        print()
        for f, (t, running, norm) in runs.items():
            ax.plot(t, running, label=f'true: exact balance, E x{f:.1f} (final {norm:.3g})')
            print(f'from records, true plant exact balance E x{f:.1f}: estimate {norm:.3g}')
        ax.axhline(1.0, color='k', ls='--', lw=1)
        ax.set_xlabel('time [s]')
        ax.set_ylabel('running Lipschitz estimate, eq. (15)')
        ax.set_title('(c) Eq. (15) from recorded pressure and angle, paper loop operators\n'
                     f'true plant: exact moment balance, p_dead 2 kPa; ramp to '
                     f'{args.reference:g} rad in 8 s; noise 0.005 rad', fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(out / 'fig14_robust_signals.png', dpi=110)
        plt.close(fig)
    print(f'wrote {out}/fig14_robust_*.png')
    return 0


if __name__ == '__main__':
    sys.exit(main())
