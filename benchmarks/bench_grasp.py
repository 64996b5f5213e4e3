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

"""Grasp over DDS at a 10 Hz camera: objects soft to rigid across the reach, E and dead zone off.

    python benchmarks/bench_grasp.py [--case NAME ...] [--out DIR]   (or run_all.py --only grasp)

Every case is one `experiment --scenario grasp` run (actuator_bringup.grasp_experiment:
plant with the object, angle estimator, the controller node in mode grasp
and the recorder as processes over DDS in a free domain): approach towards
the contact angle + 1 rad, a staircase of force set points from the
contact on, release. The plant is the TRUE one (E x0.8 / x1.2, dead zone
+-1 kPa where the case says so); the controller keeps the nominal model.
Figures on the bag's 10 Hz samples (a peak between frames is not seen; the
headless runs of grasp_headless record the force at 1 ms). One case has no
object: no contact may be reported, the estimate stays near 0 and the loop
tracks its reference. The machine's load average is in the notes.
"""

import argparse
import math
import os
import tempfile
from pathlib import Path

SECTION = 'Grasp over DDS (10 Hz camera)'
CONTACT_LIMIT_S = 0.3
SETTLE_LIMIT_S = 1.0
OVERSHOOT_LIMIT = 0.10
ESTIMATE_LIMIT = 0.10
#: The no-contact bound of docs/grip.md section 7: the largest |estimate| of the headless
#: free approaches above 0.3 rad over E x0.8-1.2 and the dead zone +-1 kPa [N].
FREE_LIMIT_N = 11.3e-6


def cases():
    """Return the benchmark's object cases (grasp_experiment.ObjectCase)."""
    from actuator_bringup.grasp_experiment import FORCE_STEPS_N, ObjectCase
    half = tuple(f / 2.0 for f in FORCE_STEPS_N)
    third = tuple(f / 3.0 for f in FORCE_STEPS_N)
    return (
        ObjectCase('rigid_2rad', 2.0),
        ObjectCase('rigid_1p4rad', 1.37),
        ObjectCase('soft300_2rad', 2.0, stiffness_n_per_m=300.0),
        ObjectCase('soft10_1p4rad', 1.37, stiffness_n_per_m=10.0),
        ObjectCase('soft2_2p8rad', 2.83, 0.6e-3, 2.0, force_steps_n=half),
        ObjectCase('rigid_2rad_E0.8_dz-1kPa', 2.0, youngs_ratio=0.8, dead_zone_pa=1000.0),
        ObjectCase('rigid_2rad_E1.2_dz+1kPa', 2.0, youngs_ratio=1.2, dead_zone_pa=3000.0,
                   force_steps_n=half),
        ObjectCase('soft10_2p8rad_E1.2_dz-1kPa', 2.83, stiffness_n_per_m=10.0, youngs_ratio=1.2,
                   dead_zone_pa=1000.0, force_steps_n=third),
        ObjectCase('soft2_1p4rad_E0.8_dz+1kPa', 1.37, stiffness_n_per_m=2.0, youngs_ratio=0.8,
                   dead_zone_pa=3000.0),
        ObjectCase('no_object_2rad', 2.0, present=False),
    )


def run_cases(selected, out_dir: Path) -> dict:
    """Run the cases in one free domain; return {name: (case, figures or error text)}."""
    from actuator_bringup.experiment import experiment_environment, select_domain
    from actuator_bringup.grasp_experiment import free_metrics, metrics, read_bag, run_case
    domain_id, reservation, _ = select_domain(None)
    results = {}
    try:
        env = experiment_environment(domain_id)
        for case in selected:
            try:
                data = read_bag(run_case(case, out_dir, env))
                results[case.name] = (case, metrics(data) if case.present
                                      else free_metrics(data))
            except (RuntimeError, OSError, KeyError, IndexError, ValueError) as exc:
                results[case.name] = (case, f'{type(exc).__name__}: {exc}')
            print(f'[bench_grasp] {case.name}: {results[case.name][1]}', flush=True)
    finally:
        if reservation is not None:
            reservation.release()
    return results


def _load() -> str:
    one, five, fifteen = os.getloadavg()
    return f'{one:.2f} {five:.2f} {fifteen:.2f}'


def table(results: dict) -> str:
    """Return the markdown table of the object cases (worst step of each)."""
    lines = ['| case | contact delay [s] | worst settling ±5 % [s] | worst overshoot [% of '
             'step] | worst estimate error [%] | peak command [kPa] | released | met |',
             '|---|---:|---:|---:|---:|---:|---|---|']
    for name, (case, m) in results.items():
        if not case.present:
            continue
        if isinstance(m, str):
            lines.append(f'| {name} | {m} | | | | | | **no** |')
            continue
        settle, over, error = worst(m)
        met = (m['contact_delay_s'] <= CONTACT_LIMIT_S and settle <= SETTLE_LIMIT_S
               and over <= OVERSHOOT_LIMIT and error <= ESTIMATE_LIMIT and m['released'])
        lines.append(f"| {name} | {m['contact_delay_s']:.2f} | {settle:.2f} | {100 * over:.1f} "
                     f"| {100 * error:.1f} | {m['peak_command_pa'] / 1e3:.2f} | "
                     f"{'yes' if m['released'] else 'NO'} | {'yes' if met else '**no**'} |")
    return '\n'.join(lines)


def worst(m: dict):
    """Return (worst settling [s], overshoot, estimate error) over a case's steps."""
    steps = m['steps']
    return (max(s['settling_time_s'] for s in steps),
            max(s['overshoot_fraction'] for s in steps),
            max(s['estimate_error_fraction'] for s in steps))


def report_rows(report, results: dict, load_before: str, load_after: str) -> None:
    """Add the rows (the worst over the object cases, the no-object case) and the table."""
    from actuator_bringup.grasp_experiment import FREE_ANGLE_RAD
    present = {n: m for n, (c, m) in results.items() if c.present and not isinstance(m, dict)}
    figures = {n: m for n, (c, m) in results.items() if c.present and isinstance(m, dict)}
    note = (f'{len(figures)} object cases over DDS ({", ".join(figures)}); load average '
            f'(1/5/15 min) {load_before} before, {load_after} after, 2 cores shared')
    if figures:
        delay = max(m['contact_delay_s'] for m in figures.values())
        settle = max(worst(m)[0] for m in figures.values())
        over = max(worst(m)[1] for m in figures.values())
        error = max(worst(m)[2] for m in figures.values())
        report.add(SECTION, 'worst contact delay after touch', delay, 's',
                   target=f'<= {CONTACT_LIMIT_S:g} s', met=delay <= CONTACT_LIMIT_S, note=note)
        report.add(SECTION, 'worst settling to ±5 % of a set point', settle, 's',
                   target=f'<= {SETTLE_LIMIT_S:g} s', met=settle <= SETTLE_LIMIT_S)
        report.add(SECTION, 'worst overshoot', 100 * over, '% of step',
                   target=f'<= {100 * OVERSHOOT_LIMIT:g} %', met=over <= OVERSHOOT_LIMIT)
        report.add(SECTION, 'worst estimate error (E x0.8-1.2, dead zone ±1 kPa)', 100 * error,
                   '%', target=f'<= {100 * ESTIMATE_LIMIT:g} %', met=error <= ESTIMATE_LIMIT)
        report.add(SECTION, 'object cases released to 0 N',
                   sum(m['released'] for m in figures.values()), f'of {len(figures)}',
                   target='all', met=all(m['released'] for m in figures.values()))
    for name, error_text in present.items():
        report.add(SECTION, f'{name}: run failed', math.nan, '', target='a run', met=False,
                   note=f'{name}: {error_text}')
    for name, (case, m) in results.items():
        if case.present:
            continue
        if isinstance(m, str):
            report.add(SECTION, f'{name}: run failed', math.nan, '', target='a run', met=False,
                       note=f'{name}: {m}')
            continue
        report.add(SECTION, f'{name}: largest published estimate above {FREE_ANGLE_RAD:g} rad',
                   1e6 * m['estimate_max_n'], 'µN', target=f'<= {1e6 * FREE_LIMIT_N:g} µN',
                   met=m['estimate_max_n'] <= FREE_LIMIT_N,
                   note=(f'{name}: no object (the grasp asked, towards 3 rad); contact '
                         f"reported: {'yes' if m['contact_reported'] else 'no'}; spread of "
                         f"the published estimate {1e6 * m['estimate_std_n']:.2f} µN (it is "
                         f"clipped at 0); peak command {m['peak_command_pa'] / 1e3:.2f} kPa"))
        report.add(SECTION, f'{name}: largest angle tracking error over the last 1 s of the hold',
                   m['tracking_error_rad'], 'rad', target='< 0.05 rad (angle tracking)',
                   met=m['tracking_error_rad'] < 0.05 and not m['contact_reported'])
    if hasattr(report, 'text'):
        report.text(SECTION, table(results))


def run(report, names=None, out=None) -> None:
    """run_all's entry: run every case (or those named) and add the rows to `report`.

    out: a directory to keep each case's bag and logs in (default: a
    temporary one, removed).
    """
    selected = [c for c in cases() if not names or c.name in names]
    before = _load()
    if out is not None:
        results = run_cases(selected, Path(out))
    else:
        with tempfile.TemporaryDirectory(prefix='bench_grasp_') as tmp:
            results = run_cases(selected, Path(tmp))
    report_rows(report, results, before, _load())


def main(argv=None) -> int:
    import sys
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from benchlib import Report
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--case', action='append', help='only this case (repeatable)')
    parser.add_argument('--out', help='keep the runs\' outputs in this directory')
    args = parser.parse_args(argv)
    report = Report()
    run(report, args.case, args.out)
    for section, markdown in getattr(report, 'texts', []):
        print(markdown)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
