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

"""The staircase over DDS: its acceptance (docs/experiments.md), measured by the experiment runner.

Each run is `ros2 run actuator_bringup experiment --scenario <file> --no-compare`:
recorder, plant, estimator and controller as four processes over DDS in a
domain of their own, the staircase 0.5, 1, 2, 3, 4, max, 2.5, 0.5 rad of
config/scenario_staircase.yaml (max and the levels out of reach as
reference_plan decides for the true plant in force), per-step metrics on the
recorded true angle (run_report, plant_sim.staircase.step_table).

- the operator controller at a 10 Hz camera for true E x0.8, x1.0, x1.2 and at
  30 Hz for the same E, three runs each: the median of the three runs' worst
  counted step (settling, overshoot, steady-state error); target at 10 Hz:
  every step within 1.0 s, overshoot <= 5 %, sse <= 0.01 rad; at 30 Hz within
  0.6 s;
- the baseline PI at 10 Hz for the same E, one run each, with a longer dwell
  (the PI needs up to 3.6 s per step, headless): the operator's worst step
  must be better than the PI's;
- DDS against headless: the share of the operator's steps whose settling
  time agrees with the run's headless twin (the run's latency, noise and
  camera phase) within one camera period, the median and largest difference.

About 12 minutes on 2 cores (21 runs of 25-45 s).
"""

import json
import math
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import yaml

E_FACTORS = (0.8, 1.0, 1.2)
RUNS = 3
OPERATOR_DWELL_S = 2.5          # the operator settles within 0.6 s: 2.5 s shows it at rest
PI_DWELL_S = 4.0                # the PI needs up to 3.6 s per step (headless, E x1.2)
ACCEPT = {10.0: 1.0, 30.0: 0.6}  # worst settling [s] per camera rate
ACCEPT_OVERSHOOT = 0.05
ACCEPT_SSE_RAD = 0.01


def _scenario_file(tmp: Path, name: str, base: str, e_factor: float, rate_hz: float,
                   dwell_s: float) -> Path:
    from actuator_bringup.scenario import scenario_path
    data = yaml.safe_load(scenario_path(base).read_text())
    s = data['scenario']
    s.update(name=name, compare_with=[], followed_by=[])
    s['staircase']['dwell_s'] = dwell_s
    s['plant']['youngs_modulus_pa'] = e_factor * s['plant']['youngs_modulus_pa']
    s['plant']['camera_rate_hz'] = rate_hz
    s['record'] = {'images': True, 'image_decimation': int(rate_hz)}   # stamps at 1 Hz
    path = tmp / f'scenario_{name}.yaml'
    path.write_text(yaml.safe_dump(data))
    return path


def _run(tmp: Path, name: str, base: str, e_factor: float, rate_hz: float, dwell_s: float):
    """One run over DDS -> (worst settling, overshoot, sse, counted steps, twin diff, wall s)."""
    from actuator_bringup.executables import resolve_executable
    from actuator_bringup.staircase_analysis import worst_row
    from plant_sim.staircase import StepResult
    path = _scenario_file(tmp, name, base, e_factor, rate_hz, dwell_s)
    start = time.monotonic()
    done = subprocess.run([resolve_executable('actuator_bringup', 'experiment'), '--scenario',
                           str(path), '--no-compare', '--out', str(tmp)],
                          capture_output=True, text=True, timeout=300)
    wall = time.monotonic() - start
    if done.returncode != 0:
        raise RuntimeError(f'{name}: exit {done.returncode}: {done.stderr[-500:]}')
    written = json.loads((tmp / name / 'metrics.json').read_text())[name]

    def rows(key):
        return [StepResult(**{k: float(v) if isinstance(v, str) else v for k, v in r.items()})
                for r in written[key]]
    steps, twin = rows('steps'), rows('headless_twin_steps')
    diff = [abs(a.settling_time_s - b.settling_time_s) for a, b in zip(steps, twin)
            if a.to_rad != a.from_rad and math.isfinite(a.settling_time_s)
            and math.isfinite(b.settling_time_s)]
    return (*worst_row(steps), diff, wall, written.get('timing', ''))


def _median(values):
    finite = [v for v in values if not math.isnan(v)]
    return statistics.median(finite) if finite else math.nan


def run(report):
    tmp = Path(tempfile.mkdtemp(prefix='bench_staircase_'))
    started = time.monotonic()
    pi = {}
    for factor in E_FACTORS:
        pi[factor] = _run(tmp, f'pi_e{int(100 * factor)}', 'staircase_pi', factor, 10.0,
                          PI_DWELL_S)
    diffs = {rate: [] for rate in ACCEPT}
    for rate, limit in ACCEPT.items():
        for factor in E_FACTORS:
            runs = [_run(tmp, f'op_{int(rate)}hz_e{int(100 * factor)}_{i}', 'staircase',
                         factor, rate, OPERATOR_DWELL_S) for i in range(RUNS)]
            settle, over, sse = (_median([r[k] for r in runs]) for k in range(3))
            diffs[rate] += [d for r in runs for d in r[4]]
            counted = runs[0][3]
            met = settle <= limit and over <= ACCEPT_OVERSHOOT and sse <= ACCEPT_SSE_RAD
            label = f'operator, {rate:g} Hz camera, true E x{factor:.1f}'
            spread = ', '.join(f'{r[0]:.2f}' for r in runs)
            kwargs = {}
            if rate == 10.0:
                kwargs = dict(baseline="baseline PI's worst settling (one run, dwell "
                                       f'{PI_DWELL_S:g} s)', baseline_value=pi[factor][0])
                met = met and settle < pi[factor][0]
            report.add('controller staircase over DDS', f'{label}: worst settling, median of '
                       f'{RUNS}', settle, 's', target=f'<= {limit:g} s, overshoot <= 5 %, sse <= '
                       f'0.01 rad' + (", better than the PI's" if rate == 10.0 else ''), met=met,
                       note=f'{label}: worst steps {spread} s; median worst overshoot '
                            f'{100 * over:.1f} %, sse {sse:.4f} rad over {counted} counted '
                            f'steps; {runs[0][6]}' + (
                                f'; PI: worst {pi[factor][0]:.2f} s, overshoot '
                                f'{100 * pi[factor][1]:.1f} %, sse {pi[factor][2]:.4f} rad'
                                if rate == 10.0 else ''), **kwargs)
            report.add('controller staircase over DDS', f'{label}: worst overshoot, median of '
                       f'{RUNS}', 100 * over, '%', target='<= 5 %', met=over <= ACCEPT_OVERSHOOT)
    minutes = (time.monotonic() - started) / 60
    for rate, values in diffs.items():
        period = 1.0 / rate
        within = sum(1 for d in values if d <= period)
        report.add('controller staircase over DDS', f'DDS vs headless twin at {rate:g} Hz: steps '
                   'whose settling agrees within one camera period', 100.0 * within / len(values),
                   '%', target=f'one camera period ({period:.3g} s)',
                   note=f'{rate:g} Hz: {within} of {len(values)} steps of the '
                        f'{RUNS * len(E_FACTORS)}'
                        ' operator runs against plant_sim.closed_loop with the run\'s measured '
                        f'latency, estimator noise and camera phase; median difference '
                        f'{statistics.median(values):.3f} s, largest {max(values):.3f} s (a DDS '
                        'overshoot across the band edge; the headless latency is constant)'
                        + (f'; {RUNS * len(E_FACTORS) * len(ACCEPT) + len(pi)} runs in '
                           f'{minutes:.1f} min' if rate == max(ACCEPT) else ''))
