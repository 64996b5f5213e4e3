"""`python -m operator_controller.report --out docs/figures`: the step-response comparison.

Headless (plant_sim, no ROS): reference 3.0 rad, plant_sim's default lag,
delay and bending dynamics, 2 kPa dead zone, 0.1 s camera, measurement
noise 0.005 rad, true E x0.8 / x1.0 / x1.2. Prints markdown tables of
plant_sim.metrics for the shipped operator controller, the paper's gain
sets as far as they can be run, and the baseline PI; writes
controller_step_operator.png and controller_step_pi.png.
"""

import argparse
import pathlib
import sys
import warnings


from actuator_model import TABLE1

from .controller import ControllerParameters, make_controller
from .stability import spectral_radius

E_FACTORS = (0.8, 1.0, 1.2)
NOMINAL = TABLE1.replace(dead_zone_pa=2000.0)

CASES = {
    'operator (shipped: K sched. k_ratio 0.6, kp 0.05, ki 2.8)': ControllerParameters(
        actuator=NOMINAL),
    'operator, paper sim. kp 1e-4, ki 11, K sched. deadbeat': ControllerParameters(
        actuator=NOMINAL, k_ratio=1.0, kp=1e-4, ki_per_s=11.0),
    'operator, paper sim. as printed (K = 1)': ControllerParameters(
        actuator=NOMINAL, k_m2_per_pa=1.0, kp=1e-4, ki_per_s=11.0),
    'operator, paper exp. kp 10, ki 0.25, K sched. deadbeat': ControllerParameters(
        actuator=NOMINAL, k_ratio=1.0, kp=10.0, ki_per_s=0.25),
    'baseline PI (kp 1000 Pa/rad, ki 15000 Pa/(rad s))': ControllerParameters(
        mode='pi', actuator=NOMINAL),
}


def run_case(params, e_factor, reference_rad=3.0, duration_s=4.0, noise=0.005, seed=1):
    from plant_sim.closed_loop import run_closed_loop
    from plant_sim.dynamics import PlantParameters, PlantSimulator
    from plant_sim.metrics import step_metrics
    true = NOMINAL.replace(youngs_modulus_pa=e_factor * NOMINAL.youngs_modulus_pa)
    plant = PlantSimulator(PlantParameters(actuator=true, noise_std_rad=noise, seed=seed))
    with warnings.catch_warnings():
        warnings.simplefilter('ignore')
        res = run_closed_loop(plant, make_controller(params), reference_rad, duration_s)
    return res, step_metrics(res.time_s, res.angle_true_rad, reference_rad, res.pressure_pa)


def main(argv=None):
    parser = argparse.ArgumentParser(prog='python -m operator_controller.report',
                                     description=__doc__.splitlines()[0])
    parser.add_argument('--out', default='.', help='output directory for the PNG files')
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    from plant_sim.metrics import format_table
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    table, records = {}, {}
    for name, params in CASES.items():
        for f in E_FACTORS:
            res, m = run_case(params, f)
            table[f'{name}, E x{f:.1f}'] = m
            records[(name, f)] = res
    print(format_table(table))
    print()
    print('| case | ' + ' | '.join(f'rho at {a:g} rad' for a in (0.5, 1, 2, 3, 4, 5)) + ' |')
    print('|---|' + '---:|' * 6)
    for name, params in CASES.items():
        rhos = [max(spectral_radius(params, a, NOMINAL.replace(
            youngs_modulus_pa=f * NOMINAL.youngs_modulus_pa)) for f in E_FACTORS)
            for a in (0.5, 1, 2, 3, 4, 5)]
        print(f'| {name} | ' + ' | '.join(f'{r:.3f}' for r in rhos) + ' |')
    for tag, name in (('operator', list(CASES)[0]), ('pi', list(CASES)[-1])):
        fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(6.4, 5.6), sharex=True)
        for f in E_FACTORS:
            res = records[(name, f)]
            ax1.plot(res.time_s, res.angle_true_rad, label=f'true E x{f:.1f}')
            ax2.step(res.time_s, res.command_pa / 1e3, where='post', label=f'E x{f:.1f}')
        ax1.axhline(3.0, color='k', lw=0.8)
        ax1.axhspan(3.0 * 0.98, 3.0 * 1.02, color='k', alpha=0.08, label='2 % band')
        p_max = CASES[name].max_pressure_pa
        ax2.axhline(p_max / 1e3, color='r', ls='--', lw=0.8, label='p_max')
        ax1.set_ylabel('true angle [rad]')
        ax2.set_ylabel('command [kPa]')
        ax2.set_xlabel('time [s]')
        ax1.set_title(name)
        ax1.legend(fontsize=8)
        ax2.legend(fontsize=8)
        ax1.grid(alpha=0.3)
        ax2.grid(alpha=0.3)
        fig.tight_layout()
        fig.savefig(out / f'controller_step_{tag}.png', dpi=110)
        plt.close(fig)
    print(f'wrote {out}/controller_step_*.png')
    return 0


if __name__ == '__main__':
    sys.exit(main())
