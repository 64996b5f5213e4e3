"""`ros2 run operator_controller robust_stability --out DIR`: a Figure 14-like robustness plot.

(a) Model based: ||A(N + dN) - A N||_Lip (eq. 15) over the operating angle
range, for the shipped gains (K scheduled at the reference), against the
true Young's modulus E (+-20 %) for true dead zones 0-3 kPa (the nominal
model compensates 2 kPa). (b) From recorded signals: headless closed-loop
runs (plant_sim, slow ramp to 3.0 rad) -> chamber pressure and true angle
-> the running Lipschitz estimate over time, like the paper's Figure 14.
Writes fig14_robust_model.png, fig14_robust_signals.png and prints a table.
No ROS is started.
"""

import argparse
import pathlib
import sys
import warnings

import numpy as np

from actuator_model import TABLE1

from .controller import ControllerParameters, OperatorController
from .operators import Operators
from .robust import lipschitz_for_plant, lipschitz_from_signals

E_FACTORS = np.linspace(0.8, 1.2, 41)
DEAD_ZONES_PA = (0.0, 1000.0, 2000.0, 3000.0)


def model_curves(params: ControllerParameters, reference_rad: float, angle_range_rad):
    """{true dead zone: array of Lipschitz norms over E_FACTORS}."""
    ctrl = OperatorController(params)
    ctrl.update(0.0, reference_rad)  # K in force for this reference
    ops = Operators(params.actuator, ctrl.k_m2_per_pa)
    e0 = params.actuator.youngs_modulus_pa
    return ops, {dz: np.array([lipschitz_for_plant(
        ops, params.actuator.replace(youngs_modulus_pa=f * e0, dead_zone_pa=dz),
        angle_range_rad) for f in E_FACTORS]) for dz in DEAD_ZONES_PA}


def signal_runs(params: ControllerParameters, ops: Operators, reference_rad: float,
                ramp_s: float = 8.0, duration_s: float = 10.0):
    """{E factor: (time_s, running estimate, estimate)} from simulated records.

    The reference ramps from 0 to reference_rad in ramp_s: slow enough that
    pressure and angle are nearly in static equilibrium, which eq. (15)
    assumes (during a fast step the plant's lag alone looks like a large dN).
    """
    from plant_sim.closed_loop import run_closed_loop
    from plant_sim.dynamics import PlantParameters, PlantSimulator
    out = {}
    for f in (0.8, 1.0, 1.2):
        true = params.actuator.replace(youngs_modulus_pa=f * params.actuator.youngs_modulus_pa)
        plant = PlantSimulator(PlantParameters(actuator=true, noise_std_rad=0.005, seed=1))
        with warnings.catch_warnings():
            warnings.simplefilter('ignore')
            res = run_closed_loop(plant, OperatorController(params),
                                  lambda t: reference_rad * min(1.0, t / ramp_s), duration_s)
        est = lipschitz_from_signals(res.pressure_pa, res.angle_true_rad, ops)
        out[f] = (res.time_s, est.running_norm, est.norm)
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog='ros2 run operator_controller robust_stability',
        description='Figure 14-like robust stability analysis (eqs. 15-16) of the shipped '
                    'operator controller over E +-20 %% and dead zones 0-3 kPa.')
    parser.add_argument('--out', default='.', help='output directory for the PNG files')
    parser.add_argument('--reference', type=float, default=3.0, help='reference [rad]')
    parser.add_argument('--max-angle', type=float, default=3.0,
                        help='upper end of the operating angle range [rad]')
    parser.add_argument('--no-signals', action='store_true',
                        help='skip panel (b) (needs plant_sim)')
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    params = ControllerParameters(actuator=TABLE1.replace(dead_zone_pa=2000.0))
    ops, curves = model_curves(params, args.reference, (0.0, args.max_angle))
    print(f'K = {ops.k_m2_per_pa:.4g} m^2/Pa (scheduled at r = {args.reference:g} rad); '
          f'operating range 0-{args.max_angle:g} rad')
    shown = (0.8, 0.9, 1.0, 1.1, 1.2)
    print('| true dead zone [kPa] | ' + ' | '.join(f'E x{f:.1f}' for f in shown) + ' |')
    print('|---|' + '---:|' * 5)
    pick = [int(np.argmin(np.abs(E_FACTORS - f))) for f in shown]
    for dz, values in curves.items():
        print(f'| {dz / 1e3:g} | ' + ' | '.join(f'{values[i]:.3g}' for i in pick) + ' |')
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for dz, values in curves.items():
        ax.semilogy(E_FACTORS, values, label=f'true dead zone {dz / 1e3:g} kPa')
    ax.axhline(1.0, color='k', ls='--', lw=1, label='robust stability bound (eq. 15)')
    ax.set_xlabel("true E / nominal E")
    ax.set_ylabel('||A(N+dN) - AN||_Lip')
    ax.set_title(f'Eq. (15), model based, y in [0, {args.max_angle:g}] rad (nominal p_dead 2 kPa)')
    ax.set_ylim(1e-2, 2e2)
    ax.grid(True, which='both', alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / 'fig14_robust_model.png', dpi=110)
    plt.close(fig)
    if not args.no_signals:
        runs = signal_runs(params, ops, args.reference)
        fig, ax = plt.subplots(figsize=(6.4, 4.2))
        for f, (t, running, norm) in runs.items():
            ax.plot(t, running, label=f'true E x{f:.1f} (final {norm:.3g})')
            print(f'signals, E x{f:.1f}: Lipschitz estimate {norm:.3g}')
        ax.axhline(1.0, color='k', ls='--', lw=1)
        ax.set_xlabel('time [s]')
        ax.set_ylabel('running Lipschitz estimate')
        ax.set_title('Eq. (15) from recorded pressure and angle\n'
                     f'(ramp to {args.reference:g} rad in 8 s, 2 kPa dead zone, noise 0.005 rad)')
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(out / 'fig14_robust_signals.png', dpi=110)
        plt.close(fig)
    print(f'wrote {out}/fig14_robust_*.png')
    return 0


if __name__ == '__main__':
    sys.exit(main())
