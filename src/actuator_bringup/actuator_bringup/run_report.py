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

"""What the experiment runner writes and prints after its runs (no rclpy).

`analyse_run`: one run's CSV, metrics.json and plot next to its bag (a step
or ramp: plant_sim.metrics.step_metrics; a staircase: the per-step table of
staircase_analysis, its loop timing and its headless twin).
`report`: the comparison of a group of runs (plot, JSON, table) and, for a
staircase group in simulation, the per-step table over DDS with the metric
definitions, the agreement with the headless twins and the headless sweep
of the true E; `report_single`: a run after the comparison (Fig. 14).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

from actuator_bringup import analysis
from actuator_bringup.graphs import DRY_RUN, SIM
from actuator_bringup.reference_plan import describe_true_plant
from actuator_bringup.scenario import controller_values

#: The true E factors of the headless sweep printed after the staircase over DDS.
SWEEP_E_FACTORS = (0.8, 1.2)


def definitions() -> str:
    """Return the per-step metrics' definitions, printed next to every staircase table."""
    from actuator_bringup.controller_study import DEFINITIONS
    return (DEFINITIONS.replace('"refused": above what the controller\'s own model reaches under '
                                'the clamp (it keeps the previous level); ', '')
            + ' Over DDS: time from the recorded reference message of each step (the bag\'s '
              'receive time), the true angle plant/angle_true at its receive times, the peak '
              'of the commands the window\'s frames caused; "left out": '
              'the level is above the reachable maximum and was not published (the previous '
              'level is held). Crossing times are interpolated linearly between samples; the '
              "band is measured against the level, not the last sample as python-control's "
              'step_info does (docs/experiments.md, "Metric definitions").')


@dataclass
class RunResult:
    scenario: object
    bag_dir: Path
    signals: object
    metrics: object            # StepMetrics (step, ramp) or None (staircase)
    lipschitz: object = None
    notes: dict = None
    plan: object = None        # reference_plan.ReferencePlan
    params: object = None      # reference_plan.LoopParameters (simulation)
    steps: list = None         # [StepResult] over DDS (staircase)
    schedule: object = None    # the recorded Schedule (staircase)
    timing: object = None      # staircase_analysis.LoopTiming (simulation)
    twin: list = None          # [StepResult] of the headless twin (simulation staircase)


def rehearsal_check(signals, truth_csv: Path) -> dict:
    """Compare the estimated angles with a rehearsal video's known angles (its CSV)."""
    import csv
    with truth_csv.open(newline='') as stream:
        known = [float(row['angle_rad']) for row in csv.DictReader(stream)]
    estimates = signals.get(analysis.ANGLE_EST)[1]
    errors = analysis.nearest_angle_errors(estimates, known) if estimates.size else estimates
    return {'truth': str(truth_csv), 'samples': int(estimates.size),
            'largest_error_rad': float(errors.max()) if errors.size else float('nan'),
            'compared_with': "the nearest of the video's known angles"}


def _timing(signals, params):
    from actuator_bringup import staircase_analysis as sa
    return sa.loop_timing(signals, 1.0 / params.camera_rate_hz, analysis.image_stamps_s(signals))


def analyse_run(scenario, bag_dir: Path, namespace: str = '', mode: str = SIM,
                truth_csv: Path | None = None, log=print, plan=None, params=None) -> RunResult:
    """CSV, metrics.json (with the signals they were computed on) and the plot of a run.

    mode: graphs.SIM, BENCH or DRY_RUN (noted in metrics.json; a dry run's
    angles come from a video, not from the actuator, so its plot has no
    Lipschitz panel and says so in the title). truth_csv: the known angles of
    a rehearsal video (`frame,angle_rad`); the estimated angles are compared
    with them and the result noted as well. plan, params: the run's
    ReferencePlan and (in simulation) LoopParameters.
    """
    from actuator_bringup import staircase_analysis as sa
    from actuator_bringup.reference_plan import describe_loop
    signals = analysis.load_signals(bag_dir, name=scenario.name, namespace=namespace)
    notes = {'mode': mode, 'signals': analysis.metric_signals(signals)}
    result = RunResult(scenario, bag_dir, signals, None, notes=notes, plan=plan, params=params)
    if plan is not None:
        notes['reference'] = plan.describe()
    if params is not None and mode == SIM:
        notes['loop'] = describe_loop(params)
        result.timing = _timing(signals, params)
        notes['timing'] = result.timing.describe()
    if truth_csv is not None and Path(truth_csv).is_file():
        notes['rehearsal'] = rehearsal_check(signals, Path(truth_csv))
        log(f'[{scenario.name}] dry run: {notes["rehearsal"]["samples"]} estimated angles, '
            f'largest error {notes["rehearsal"]["largest_error_rad"]:.4f} rad against the '
            "video's known angles")
    analysis.export_csv(signals, bag_dir / f'{scenario.name}.csv')
    if scenario.kind == 'staircase':
        result.schedule = sa.recorded_schedule(signals, plan.schedule if plan else None)
        top = plan.reach.top_rad if plan is not None else math.inf
        result.steps = sa.run_steps(signals, result.schedule, top)
        notes['steps'] = sa.steps_json(result.steps)
        notes['definitions'] = definitions()
        if result.timing is not None:
            _res, result.twin = sa.headless_twin(params, result.schedule, result.timing, top)
            notes['headless_twin_steps'] = sa.steps_json(result.twin)
        (bag_dir / 'metrics.json').write_text(json.dumps({scenario.name: notes}, indent=2)
                                              + '\n')
    else:
        result.metrics = analysis.run_metrics(signals, scenario.reference_rad)
        analysis.write_metrics({scenario.name: result.metrics}, bag_dir / 'metrics.json',
                               {scenario.name: notes})
    title = f'{scenario.name}: {scenario.description}'
    if 'loop' in notes:
        title += '\n' + notes['loop'].replace('; ', '\n')
    if mode == DRY_RUN:   # the open loop: the video does not answer the pressure
        title += "\ndry run: the angle is the video's, not the actuator's answer to the pressure"
    elif scenario.kind != 'staircase':
        # A staircase's transients, not dN, would dominate eq. (15) from its records
        # (docs/experiments.md); Fig. 14 is a ramp run (robust_exact).
        result.lipschitz = analysis.lipschitz_series(signals, controller_values(scenario))
    analysis.plot_runs([signals], bag_dir / f'{scenario.name}.png', title=title,
                       lipschitz={scenario.name: result.lipschitz})
    return result


def _step_table_text(results) -> str:
    from actuator_bringup import staircase_analysis as sa
    head = results[0]
    return sa.format_steps({r.scenario.name: r.steps for r in results}, head.plan.requested,
                           {r.scenario.name: r.plan.left_out for r in results})


def staircase_text(results, sweep_factors=SWEEP_E_FACTORS) -> tuple:
    """Return (printed text, JSON dict) of a group of staircase runs (see the module docstring)."""
    from actuator_bringup import staircase_analysis as sa
    head = results[0]
    lines = [f'Staircase over DDS ({head.notes["mode"]}): {head.plan.describe()}']
    if head.params is not None and head.notes['mode'] == SIM:
        lines.append(head.notes['loop'])
    lines += ['', _step_table_text(results), '', definitions()]
    rows = [(r.scenario.name, 'DDS', 1.0, r.steps) for r in results]
    data = {'definitions': definitions(),
            'runs': {r.scenario.name: {'reference': r.plan.describe(),
                                       'steps': sa.steps_json(r.steps)} for r in results}}
    twins = [r for r in results if r.twin is not None]
    if twins:
        lines += ['', 'The same staircase headless (plant_sim.closed_loop, the same parameters '
                  "through the nodes' mappings), with each run's measured latency, estimator "
                  "noise and camera phase, against DDS: settling per step",
                  ''] + [f'- {r.scenario.name}: {r.timing.describe()}' for r in twins] + [
                  '', sa.format_agreement({r.scenario.name: r.steps for r in twins},
                                          {r.scenario.name: r.twin for r in twins},
                                          head.plan.requested)]
        rows += [(r.scenario.name, 'headless twin', 1.0, r.twin) for r in twins]
        for r in twins:
            data['runs'][r.scenario.name].update(timing=r.timing.describe(),
                                                 headless_twin=sa.steps_json(r.twin))
        sweep = {}
        for r in twins:
            for factor, (plan, steps) in sa.sweep(r.scenario, sweep_factors, r.timing).items():
                rows.append((r.scenario.name, 'headless', factor, steps))
                sweep.setdefault(factor, {})[r.scenario.name] = (plan, steps)
        lines += ['', 'Headless sweep of the true E '
                  f'(x{", x".join(f"{f:g}" for f in sweep_factors)}'
                  "; each run's latency and noise, the same procedure; levels the true plant "
                  'cannot reach are left out):']
        for factor, cases in sweep.items():
            plans = list(cases.values())
            lines += ['', f'true E x{factor:g}: {plans[0][0].reach.describe()}', '',
                      sa.format_steps({n: s for n, (_p, s) in cases.items()},
                                      plans[0][0].requested,
                                      {n: p.left_out for n, (p, _s) in cases.items()})]
            data.setdefault('headless_sweep', {})[f'{factor:g}'] = {
                n: sa.steps_json(s) for n, (_p, s) in cases.items()}
    lines += ['', 'Worst counted step (reachable levels that changed):', '',
              sa.format_worst(rows)]
    return '\n'.join(lines), data


def report(results, log=print) -> None:
    """Report the comparison of a group of runs: plot, JSON and the printed tables."""
    from plant_sim.metrics import format_table
    head = results[0].bag_dir
    if len(results) > 1:
        analysis.plot_runs([r.signals for r in results], head / 'comparison.png',
                           title=' vs '.join(r.scenario.name for r in results)
                           + (f'\n{describe_true_plant(results[0].params)}'
                              if 'loop' in results[0].notes else ''),
                           lipschitz={r.scenario.name: r.lipschitz for r in results})
        log(f'comparison plot: {head / "comparison.png"}')
    if all(r.steps is not None for r in results):
        text, data = staircase_text(results)
        (head / 'staircase.json').write_text(json.dumps(data, indent=2) + '\n')
        log(text)
        log(f'staircase tables: {head / "staircase.json"}')
        if results[0].notes.get('mode') == SIM:
            log(robustness_text(head))
        return
    step_runs = [r for r in results if r.metrics is not None]
    if len(step_runs) > 1:
        analysis.write_metrics({r.scenario.name: r.metrics for r in step_runs},
                               head / 'comparison_metrics.json',
                               {r.scenario.name: r.notes for r in step_runs})
    log(format_table({r.scenario.name: r.metrics for r in step_runs}))
    used = {(r.notes['signals']['angle'], r.notes['signals']['pressure']) for r in step_runs}
    for angle, pressure in sorted(used, key=str):
        log(f'metrics on {angle}' + (' (the estimate: a bench has no ground truth)'
                                     if angle == analysis.ANGLE_EST else '')
            + (f', peak of {pressure}' if pressure else ''))


def robustness_text(directory: Path) -> str:
    """Draw a small robustness map into directory; return its text.

    Headless, the default loop and the linearised-PI baseline, on
    robustness_map.REPORT_GRID of the declared set.
    """
    from actuator_bringup import robustness_map
    text, path = robustness_map.report_map(directory)
    grid = robustness_map.REPORT_GRID
    return ('Robustness map (headless staircase at 10 Hz, a fresh controller per plant; E x'
            + '/'.join(f'{x:g}' for x in grid['x_values']) + ' against '
            + '/'.join(str(y) for y in grid['y_values'])
            + ' extra samples late, the rest at the nominal rig; the full map: '
            'python -m actuator_bringup.robustness_map):\n\n' + text
            + f'robustness map: {path}')


def lipschitz_verdict(value: float, mode: str) -> str:
    """Return what a record-based eq. (15) value can say, for this value and mode."""
    if mode == 'operator':
        return ('; A = 0: A(N + dN) - A N is identically 0, eq. 15 holds for every dN and says '
                'nothing about this loop, whose stability rests on C (docs/controller.md)')
    if not math.isfinite(value):
        return '; no pair of samples far enough apart: no estimate'
    if value >= 1.0:
        return ('; >= 1: the condition of eq. 15 FAILS (a record gives a lower bound of the '
                'norm, so a value >= 1 is conclusive)')
    return ('; < 1 on the pairs this run visited: a record gives only a lower bound of the norm, '
            'so this does not show that eq. 15 holds (model-based value: '
            'benchmarks/figures/robust_stability.py)')


def report_single(result, log=print) -> None:
    """Report a run after the comparison: its metrics and, for Fig. 14, the eq. (15) estimate."""
    from actuator_bringup import staircase_analysis as sa
    lines = [f'[{result.scenario.name}] {result.scenario.description}']
    if 'loop' in result.notes:
        lines.append(f'  {result.notes["loop"]}')
    if result.lipschitz is not None:
        final = float(result.lipschitz[1][-1])
        mode = result.params.controller.mode if result.params is not None else '?'
        text = (f'  eq. (15) from the records with the operators that ran (mode {mode}), final '
                f'running estimate {final:.3g} over DDS')
        if result.timing is not None:
            twin = sa.lipschitz_twin(result.params, result.plan, result.timing,
                                     controller_values(result.scenario))
            if twin is not None:
                text += (f', {float(twin[1][-1]):.3g} in its headless twin '
                         f'({result.timing.describe()})')
        lines.append(text + lipschitz_verdict(final, mode))
    lines.append(f'  plot: {result.bag_dir / (result.scenario.name + ".png")}')
    log('\n'.join(lines))
