"""`ros2 run actuator_bringup export BAG --out CSV`: bag -> CSV, step metrics, plots.

One CSV row per Float64 message (time since the step, every Float64 topic
held at that time); optionally the step metrics as JSON, a PNG like the
paper's Figs. 12-14, and a second bag overlaid in the same figure and table.
"""

import argparse
import sys
from pathlib import Path

from actuator_bringup.bag_format import BagError


def main(args=None) -> int:
    parser = argparse.ArgumentParser(prog='ros2 run actuator_bringup export',
                                     description='Export a recorded experiment bag to CSV, '
                                                 'metrics and plots.')
    parser.add_argument('bag', help='bag directory')
    parser.add_argument('--out', required=True, help='CSV file to write')
    parser.add_argument('--metrics', help='also write the step metrics to this JSON file')
    parser.add_argument('--plot', help='also write a PNG figure (angle, pressure) here')
    parser.add_argument('--compare', nargs='*', default=[], metavar='BAG',
                        help='other bags to overlay in the figure and the metrics table')
    opts = parser.parse_args(sys.argv[1:] if args is None else args)

    from actuator_bringup import analysis
    try:
        runs = [analysis.load_signals(opts.bag)] + [analysis.load_signals(b)
                                                     for b in opts.compare]
        analysis.export_csv(runs[0], opts.out)
        print(f'export: wrote {opts.out}')
        try:
            metrics = {run.name: analysis.run_metrics(run) for run in runs}
        except BagError as exc:
            metrics = {}
            print(f'export: no step metrics: {exc}', file=sys.stderr)
        if metrics:
            from plant_sim.metrics import format_table
            print(format_table(metrics))
            if opts.metrics:
                analysis.write_metrics(metrics, opts.metrics)
        if opts.plot:
            analysis.plot_runs(runs, opts.plot, title=Path(opts.bag).name)
            print(f'export: wrote {opts.plot}')
    except BagError as exc:
        print(f'export: {exc}', file=sys.stderr)
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main())
