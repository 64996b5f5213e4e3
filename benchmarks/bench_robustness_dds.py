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

"""Robustness over DDS: the held-out plants, a fresh controller process per plant, 10 Hz.

    python benchmarks/bench_robustness_dds.py [--plants 20] [--modes operator linearised_pi]

For every held-out plant of plant_sim.uncertainty (fixed seeds, never used for
tuning) and every mode, one `ros2 run actuator_bringup experiment` run
(recorder, plant, estimator and controller as processes over DDS in a domain
of their own; bench_staircase.py's way) of the staircase 0.5, 1, 2, 3, 4,
max, 2.5, 0.5 rad at a 10 Hz camera, the TRUE plant set to the drawn one: E,
dead zone, regulator lag, tube delay, bending, and "the angle d samples late"
as plant_sim's camera latency (camera_latency_frames = d: the image of frame
k shows frame k - d, on top of the rig's own frame -> command latency). The
sample jitter of the set is DDS's own (not added). The angle noise is the
estimator's on the rendered images. Then the project's rig at E x0.8/1.0/1.2.

Prints per mode: plants whose every counted step settles within 1.5 s with
overshoot <= 5 % (on the recorded true angle), the median worst settling, and
the rig's worst steps. Writes the rows to --json. About 40 s per run.
"""

import argparse
import json
import math
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import yaml

from plant_sim.uncertainty import held_out_set, nominal

SETTLE_LIMIT_S = 1.5
OVERSHOOT_LIMIT = 0.05
DWELL_S = 3.0
RATE_HZ = 10.0


def _scenario(tmp: Path, name: str, case, mode: str) -> Path:
    from actuator_bringup.scenario import scenario_path
    data = yaml.safe_load(scenario_path('staircase').read_text())
    s = data['scenario']
    s.update(name=name, compare_with=[], followed_by=[], description=case.label())
    s['staircase']['dwell_s'] = DWELL_S
    params = case.plant_parameters()
    s['plant'].update(
        youngs_modulus_pa=float(params.actuator.youngs_modulus_pa),
        dead_zone_pa=float(params.actuator.dead_zone_pa),
        regulator_time_constant_s=float(params.regulator_time_constant_s),
        tube_delay_s=float(params.tube_delay_s),
        natural_frequency_rad_s=float(params.natural_frequency_rad_s),
        damping_ratio=float(params.damping_ratio), camera_rate_hz=RATE_HZ,
        camera_latency_frames=int(case.late_samples), seed=int(case.seed) % (2 ** 31))
    s['controller'] = {'config': 'operator.yaml', 'parameters': {'mode': mode}}
    s['record'] = {'images': True, 'image_decimation': int(RATE_HZ)}
    path = tmp / f'scenario_{name}.yaml'
    path.write_text(yaml.safe_dump(data))
    return path


def run_case(tmp: Path, name: str, case, mode: str) -> dict:
    """One run over DDS -> {worst settling, overshoot, counted steps, passed, wall}."""
    from actuator_bringup.executables import resolve_executable
    from actuator_bringup.staircase_analysis import worst_row
    from plant_sim.staircase import StepResult
    path = _scenario(tmp, name, case, mode)
    start = time.monotonic()
    done = subprocess.run([resolve_executable('actuator_bringup', 'experiment'), '--scenario',
                           str(path), '--no-compare', '--out', str(tmp)],
                          capture_output=True, text=True, timeout=400)
    wall = time.monotonic() - start
    if done.returncode != 0:
        return {'name': name, 'mode': mode, 'case': case.label(), 'error':
                f'exit {done.returncode}: {done.stderr[-300:]}', 'passed': False,
                'settling_s': math.inf, 'overshoot': math.nan, 'wall_s': wall}
    written = json.loads((tmp / name / 'metrics.json').read_text())[name]
    steps = [StepResult(**{k: float(v) if isinstance(v, str) else v for k, v in r.items()})
             for r in written['steps']]
    settle, over, _sse, counted = worst_row(steps)
    return {'name': name, 'mode': mode, 'case': case.label(), 'settling_s': settle,
            'overshoot': over, 'counted': counted, 'wall_s': wall,
            'passed': bool(settle <= SETTLE_LIMIT_S and over <= OVERSHOOT_LIMIT)}


def _fmt(v):
    return 'never' if not math.isfinite(v) else f'{v:.2f}'


SECTION = 'robustness on the declared set, over DDS'
TARGET_FRACTION = 0.9
RIG_LIMIT_S = 1.0


def measure(plants=20, modes=('operator', 'linearised_pi'), json_path=None) -> list:
    """Return one row per run (held-out plants, then the rig, per mode); rows go to json_path."""
    tmp = Path(tempfile.mkdtemp(prefix='bench_robustness_dds_'))
    rows = []
    held_out = held_out_set(plants)
    rig = [nominal().replace(e_factor=e) for e in (0.8, 1.0, 1.2)]
    for mode in modes:
        for i, case in enumerate(held_out):
            row = run_case(tmp, f'{mode}_held_{i}', case, mode)
            row['set'] = 'held-out'
            rows.append(row)
            print(f"{mode} held-out {i}: {'PASS' if row['passed'] else 'fail'} "
                  f"{_fmt(row['settling_s'])} s / {100 * row['overshoot']:.1f} % "
                  f"({row['wall_s']:.0f} s) {case.label()} {row.get('error', '')}", flush=True)
            if json_path:
                Path(json_path).write_text(json.dumps(rows, indent=1, default=str))
        for case in rig:
            row = run_case(tmp, f'{mode}_rig_{int(100 * case.e_factor)}', case, mode)
            row['set'] = 'rig'
            row['e_factor'] = case.e_factor
            rows.append(row)
            print(f"{mode} rig E x{case.e_factor:.1f}: {_fmt(row['settling_s'])} s / "
                  f"{100 * row['overshoot']:.1f} % {row.get('error', '')}", flush=True)
            if json_path:
                Path(json_path).write_text(json.dumps(rows, indent=1, default=str))
    return rows


def summary(rows, mode) -> dict:
    """Return passed, plants, median worst settling [s], worst overshoot and the rig rows."""
    held = [r for r in rows if r['mode'] == mode and r['set'] == 'held-out']
    overs = [r['overshoot'] for r in held if not math.isnan(r['overshoot'])]
    return {'passed': sum(r['passed'] for r in held), 'plants': len(held),
            'median_s': statistics.median(r['settling_s'] for r in held),
            'worst_overshoot': max(overs, default=math.nan),
            'rig': [r for r in rows if r['mode'] == mode and r['set'] == 'rig']}


def table(rows, modes) -> str:
    """Return the markdown table of the runs."""
    lines = ['| mode | held-out passed | median worst settling [s] | worst overshoot [%] | '
             'rig E x0.8 / 1.0 / 1.2 |', '|---|---:|---:|---:|---|']
    for mode in modes:
        s = summary(rows, mode)
        lines.append(f"| {mode} | {s['passed']}/{s['plants']} "
                     f"({100 * s['passed'] / s['plants']:.0f} %) | {_fmt(s['median_s'])} | "
                     f"{100 * s['worst_overshoot']:.1f} | " + ' / '.join(
                         f"{_fmt(r['settling_s'])} s, {100 * r['overshoot']:.1f} %"
                         for r in s['rig']) + ' |')
    return '\n'.join(lines)


def run(report, plants=20, modes=('operator', 'linearised_pi')):
    """Add the DDS figures (default vs linearised_pi, held-out and rig) to `report`."""
    started = time.monotonic()
    rows = measure(plants, modes, '/tmp/bench_robustness_dds.json')
    op, base = summary(rows, modes[0]), summary(rows, modes[1])
    report.add(SECTION, f'{modes[0]} (default): held-out plants passing over DDS (every step '
               '<= 1.5 s, <= 5 %)', 100 * op['passed'] / op['plants'], '%', target='>= 90 %',
               met=op['passed'] / op['plants'] >= TARGET_FRACTION,
               note=f"{op['passed']}/{op['plants']} held-out plants, a fresh controller process "
                    f"each; {modes[1]}: {base['passed']}/{base['plants']}")
    report.add(SECTION, f'{modes[0]} (default): held-out median worst-step settling over DDS',
               op['median_s'], 's', baseline=modes[1], baseline_value=base['median_s'],
               target=f"ahead of {modes[1]}'s", met=op['median_s'] < base['median_s'])
    for r in op['rig']:
        met = r['settling_s'] <= RIG_LIMIT_S and r['overshoot'] <= OVERSHOOT_LIMIT
        report.add(SECTION, f"{modes[0]} (default): rig E x{r['e_factor']:.1f} worst settling "
                   'over DDS', r['settling_s'], 's', target=f'<= {RIG_LIMIT_S:g} s, overshoot '
                   '<= 5 %', met=met,
                   note=f"rig E x{r['e_factor']:.1f} over DDS: worst overshoot "
                        f"{100 * r['overshoot']:.1f} %")
    report.text(SECTION, table(rows, modes) + f'\n\n({(time.monotonic() - started) / 60:.1f} '
                f'min, {len(rows)} runs; `python benchmarks/bench_robustness_dds.py --plants '
                f'{plants}`)')


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--plants', type=int, default=20)
    parser.add_argument('--modes', nargs='+', default=['operator', 'linearised_pi'])
    parser.add_argument('--json', default='/tmp/bench_robustness_dds.json')
    args = parser.parse_args(argv)
    started = time.monotonic()
    rows = measure(args.plants, args.modes, args.json)
    print('\n' + table(rows, args.modes))
    print(f'\n({(time.monotonic() - started) / 60:.1f} min, {len(rows)} runs; '
          f'rows in {args.json})')


if __name__ == '__main__':
    main()
