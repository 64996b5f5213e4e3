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

r"""Robustness map: the staircase headless over a grid of the declared set, as heat maps.

    python -m actuator_bringup.robustness_map --modes operator linearised_pi pi \
        --y late_samples --out robustness.png

For every mode, every grid point (E factor on x, one other dimension of
plant_sim.uncertainty on y, the rest at the nominal rig) runs one fresh
controller on the staircase (actuator_bringup.plant_set.run_plant) and
records the worst step's settling time and overshoot; the figure has one
row per mode, worst settling and worst overshoot side by side, the
acceptance (1.5 s, 5 %) marked in each cell's text. The table of values is
written beside the figure (.json). No rclpy; matplotlib with the Agg backend.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from operator_controller import MODES, ControllerParameters
from plant_sim import uncertainty

from .plant_set import DWELL_S, OVERSHOOT_LIMIT, SETTLE_LIMIT_S, run_plant

#: y dimensions: name -> (PlantCase field, default grid, axis label, scale for the label).
Y_DIMENSIONS = {
    'late_samples': ('late_samples', (0, 1, 2, 3), 'angle late [extra samples]', 1.0),
    'regulator_lag': ('regulator_time_constant_s', (0.02, 0.05, 0.1, 0.15),
                      'regulator lag [ms]', 1e3),
    'dead_zone': ('dead_zone_pa', (0.0, 1000.0, 2000.0, 3000.0, 4000.0), 'dead zone [kPa]', 1e-3),
    'tube_delay': ('tube_delay_s', (0.0, 0.015, 0.03), 'tube delay [ms]', 1e3),
    'bending': ('natural_frequency_rad_s', (15.0, 30.0, 100.0, 300.0),
                'bending natural frequency [rad/s]', 1.0),
    'jitter': ('jitter_s', (0.0, 0.0075, 0.015), 'jitter [ms]', 1e3),
}
E_GRID = (0.6, 0.8, 1.0, 1.2, 1.4)


@dataclass(frozen=True)
class MapResult:
    """settling_s[mode], overshoot[mode]: arrays (len(y), len(x)); the axes."""

    modes: tuple
    x_values: tuple
    y_name: str
    y_values: tuple
    settling_s: dict
    overshoot: dict

    def to_json(self) -> dict:
        def clean(a):
            return [[None if not math.isfinite(v) else float(v) for v in row] for row in a]

        return {'modes': list(self.modes), 'e_factors': list(self.x_values),
                'y': self.y_name, 'y_values': list(self.y_values),
                'settling_s': {m: clean(self.settling_s[m]) for m in self.modes},
                'overshoot': {m: clean(self.overshoot[m]) for m in self.modes}}


def compute_map(modes=('operator', 'linearised_pi'), x_values=E_GRID, y_name='late_samples',
                y_values=None, dwell_s: float = DWELL_S, base=None, params=None) -> MapResult:
    """Run every (mode, y, E) point; params: {mode: ControllerParameters} overrides."""
    field, default, _label, _scale = Y_DIMENSIONS[y_name]
    y_values = tuple(default if y_values is None else y_values)
    base = uncertainty.nominal() if base is None else base
    params = params or {}
    settle, over = {}, {}
    for mode in modes:
        p = params.get(mode, ControllerParameters(mode=mode))
        s = np.full((len(y_values), len(x_values)), math.nan)
        o = np.full_like(s, math.nan)
        for i, y in enumerate(y_values):
            for j, e in enumerate(x_values):
                run = run_plant(p, base.replace(e_factor=float(e), **{field: y}), dwell_s=dwell_s)
                s[i, j], o[i, j] = run.settling_s, run.overshoot
        settle[mode], over[mode] = s, o
    return MapResult(tuple(modes), tuple(x_values), y_name, y_values, settle, over)


#: The main job's small map (run_report): E x0.6/1.0/1.4 against 0/1/3 extra samples late.
REPORT_GRID = {'x_values': (0.6, 1.0, 1.4), 'y_name': 'late_samples', 'y_values': (0, 1, 3)}


def format_text(result: MapResult) -> str:
    """Markdown: worst settling [s] / worst overshoot [%] per mode, y (rows) and E (columns)."""
    _field, _default, label, scale = Y_DIMENSIONS[result.y_name]
    lines = []
    for mode in result.modes:
        lines += [f'{mode}: worst settling [s] / worst overshoot [%] (* = outside '
                  f'{SETTLE_LIMIT_S:g} s / {100 * OVERSHOOT_LIMIT:g} %)', '',
                  f'| {label} | ' + ' | '.join(f'E x{x:g}' for x in result.x_values) + ' |',
                  '|---|' + '---:|' * len(result.x_values)]
        for i, y in enumerate(result.y_values):
            cells = []
            for j in range(len(result.x_values)):
                t, o = result.settling_s[mode][i, j], result.overshoot[mode][i, j]
                bad = not (t <= SETTLE_LIMIT_S and o <= OVERSHOOT_LIMIT)
                cells.append(('never' if not math.isfinite(t) else f'{t:.2f}')
                             + f' / {100 * o:.0f}' + ('*' if bad else ''))
            lines.append(f'| {y * scale:g} | ' + ' | '.join(cells) + ' |')
        lines.append('')
    return '\n'.join(lines)


def report_map(directory: Path, modes=('operator', 'linearised_pi')):
    """Draw the main job's small map (REPORT_GRID) headless; return (text, PNG path)."""
    result = compute_map(tuple(modes), **REPORT_GRID)
    path = draw_map(result, Path(directory) / 'robustness_map.png')
    path.with_suffix('.json').write_text(json.dumps(result.to_json(), indent=1))
    return format_text(result), path


def draw_map(result: MapResult, path: Path, settle_cap_s: float = 3.0) -> Path:
    """Heat maps (worst settling | worst overshoot), one row per mode, saved to path (PNG)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    _field, _default, label, scale = Y_DIMENSIONS[result.y_name]
    rows = len(result.modes)
    fig, axes = plt.subplots(rows, 2, figsize=(9.5, 2.6 * rows + 0.6), squeeze=False)
    for r, mode in enumerate(result.modes):
        for c, (values, title, cap, limit, unit) in enumerate((
                (result.settling_s[mode], 'worst settling [s]', settle_cap_s, SETTLE_LIMIT_S, 's'),
                (100 * result.overshoot[mode], 'worst overshoot [%]', 50.0,
                 100 * OVERSHOOT_LIMIT, '%'))):
            ax = axes[r][c]
            shown = np.where(np.isfinite(values), np.minimum(values, cap), cap)
            image = ax.imshow(shown, origin='lower', aspect='auto', cmap='RdYlGn_r',
                              vmin=0.0, vmax=cap)
            for i in range(values.shape[0]):
                for j in range(values.shape[1]):
                    v = values[i, j]
                    text = 'never' if not math.isfinite(v) else f'{v:.2g}'
                    ax.text(j, i, text + ('' if v <= limit else '*'), ha='center', va='center',
                            fontsize=7)
            ax.set_xticks(range(len(result.x_values)),
                          [f'{x:g}' for x in result.x_values], fontsize=7)
            ax.set_yticks(range(len(result.y_values)),
                          [f'{y * scale:g}' for y in result.y_values], fontsize=7)
            ax.set_title(f'{mode}: {title}', fontsize=8)
            ax.set_xlabel('E factor', fontsize=7)
            ax.set_ylabel(label, fontsize=7)
            fig.colorbar(image, ax=ax, fraction=0.046)
    fig.suptitle(f'Staircase headless at 10 Hz; * = outside {SETTLE_LIMIT_S:g} s / '
                 f'{100 * OVERSHOOT_LIMIT:g} %; other dimensions at the nominal rig', fontsize=8)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _parse(argv):
    parser = argparse.ArgumentParser(prog='python -m actuator_bringup.robustness_map',
                                     description=__doc__.split('\n')[0])
    parser.add_argument('--modes', nargs='+', default=['operator', 'linearised_pi', 'pi'],
                        choices=MODES)
    parser.add_argument('--y', default='late_samples', choices=sorted(Y_DIMENSIONS))
    parser.add_argument('--y-values', nargs='+', type=float, default=None)
    parser.add_argument('--e-factors', nargs='+', type=float, default=list(E_GRID))
    parser.add_argument('--dwell', type=float, default=DWELL_S, help='s per level')
    parser.add_argument('--out', default='robustness_map.png', help='PNG path (.json beside)')
    args = parser.parse_args(argv)
    if args.dwell <= 0 or any(not 0.1 <= e <= 5.0 for e in args.e_factors):
        parser.error('--dwell must be > 0 and every E factor in [0.1, 5]')
    if args.y == 'late_samples' and args.y_values:
        if any(v != int(v) or v < 0 for v in args.y_values):
            parser.error('late_samples values must be integers >= 0')
        args.y_values = [int(v) for v in args.y_values]
    return args


def main(argv=None) -> int:
    args = _parse(sys.argv[1:] if argv is None else argv)
    result = compute_map(tuple(args.modes), tuple(args.e_factors), args.y, args.y_values,
                         args.dwell)
    path = draw_map(result, Path(args.out))
    path.with_suffix('.json').write_text(json.dumps(result.to_json(), indent=1))
    print(f'wrote {path} and {path.with_suffix(".json")}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
