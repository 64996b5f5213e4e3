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

"""`ros2 run actuator_bringup analyse BAG`: an experiment bag -> CSV, step metrics, plots.

One CSV row per Float64 message (time since the step, every Float64 topic
held at that time); the step metrics as a table (and JSON), or with
--staircase the per-step table of a staircase (staircase_analysis); a PNG
like the paper's Figs. 12-14, other bags overlaid in the same figure and
table. The experiment-free CSV export of any bag is `ros2 run actuator_bags
export`.
"""

import argparse
import sys
from pathlib import Path

from actuator_bags.bag_format import BagError


def main(args=None) -> int:
    parser = argparse.ArgumentParser(prog='ros2 run actuator_bringup analyse',
                                     description='Analyse a recorded experiment bag: CSV, '
                                                 'step metrics and plots.')
    parser.add_argument('bag', help='bag directory')
    parser.add_argument('--out', help='also write the CSV (time since the step) here')
    parser.add_argument('--metrics', help='also write the step metrics to this JSON file')
    parser.add_argument('--plot', help='also write a PNG figure (angle, pressure) here')
    parser.add_argument('--compare', nargs='*', default=[], metavar='BAG',
                        help='other bags to overlay in the figure and the metrics table')
    parser.add_argument('--staircase', action='store_true',
                        help='the per-step table of a staircase (each new value of the '
                             'recorded reference is a step) instead of one step\'s metrics')
    opts = parser.parse_args(sys.argv[1:] if args is None else args)

    from actuator_bringup import analysis
    try:
        runs = [analysis.load_signals(opts.bag)] + [analysis.load_signals(b)
                                                     for b in opts.compare]
        if opts.out:
            analysis.export_csv(runs[0], opts.out)
            print(f'analyse: wrote {opts.out}')
        if opts.staircase:
            _staircase_tables(runs, opts.metrics)
        else:
            _step_tables(runs, opts.metrics)
        if opts.plot:
            analysis.plot_runs(runs, opts.plot, title=Path(opts.bag).name)
            print(f'analyse: wrote {opts.plot}')
    except (BagError, ValueError) as exc:
        print(f'analyse: {exc}', file=sys.stderr)
        return 1
    return 0


def _step_tables(runs, metrics_path):
    from actuator_bringup import analysis
    try:
        metrics = {run.name: analysis.run_metrics(run) for run in runs}
    except BagError as exc:
        print(f'analyse: no step metrics: {exc}', file=sys.stderr)
        return
    from plant_sim.metrics import format_table
    print(format_table(metrics))
    if metrics_path:
        analysis.write_metrics(metrics, metrics_path)


def _staircase_tables(runs, metrics_path):
    """Print the per-step table of each run (ValueError: no reference recorded)."""
    import json

    from actuator_bringup import staircase_analysis as sa
    from actuator_bringup.run_report import definitions
    steps = {run.name: sa.run_steps(run, sa.recorded_schedule(run)) for run in runs}
    for name, table in steps.items():
        print(f'{name}:\n' + sa.format_steps({name: table}, tuple(r.to_rad for r in table)))
    print(definitions())
    if metrics_path:
        Path(metrics_path).write_text(json.dumps({n: sa.steps_json(t) for n, t in steps.items()},
                                                 indent=2) + '\n')


if __name__ == '__main__':
    sys.exit(main())
