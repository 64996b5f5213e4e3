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

"""Small helpers shared by the benchmark modules (no test framework needed).

Each `bench_*.py` in this folder defines `run(report)` and adds rows with
`report.add(...)`. `run_all.py` runs them all in one process, one after the
other, and rewrites docs/BENCHMARKS.md, so every ratio compares figures
measured in the same run on the same machine.
"""

import statistics
import time
from dataclasses import dataclass, field


def median_time_s(fn, repeat=7, number=1, warmup=1, clock=time.perf_counter):
    """Median over `repeat` rounds of the time of `number` calls to fn, per call [s].

    `clock`: wall time by default; time.process_time measures this process's
    CPU time, which other jobs on a shared machine stretch much less.
    """
    for _ in range(warmup):
        fn()
    rounds = []
    for _ in range(repeat):
        start = clock()
        for _ in range(number):
            fn()
        rounds.append((clock() - start) / number)
    return statistics.median(rounds)


@dataclass
class Row:
    section: str
    metric: str
    value: float
    unit: str
    baseline: str = ''
    baseline_value: float = float('nan')
    target: str = ''
    met: object = None
    note: str = ''

    @property
    def ratio(self) -> float:
        if self.baseline_value and self.baseline_value == self.baseline_value:
            return self.value / self.baseline_value
        return float('nan')


@dataclass
class Report:
    rows: list = field(default_factory=list)
    texts: list = field(default_factory=list)   # (section, markdown) in the order added

    def text(self, section, markdown):
        """Add a free-form markdown block (a table, a paragraph) to a section of this run."""
        self.texts.append((section, markdown.strip('\n')))
        print(f'  {section}: text block, {markdown.count(chr(10)) + 1} lines', flush=True)

    def sections(self) -> list:
        """Return the sections this run wrote into, in the order they first appear."""
        names = []
        for name in [row.section for row in self.rows] + [sec for sec, _ in self.texts]:
            if name not in names:
                names.append(name)
        return names

    def add(self, section, metric, value, unit, baseline='', baseline_value=float('nan'),
            target='', met=None, note=''):
        """Add one measured figure. ratio = value / baseline_value (same run)."""
        row = Row(section, metric, float(value), unit, baseline, float(baseline_value),
                  target, met, note)
        self.rows.append(row)
        print(f'  {section}: {metric} = {value:.4g} {unit}'
              + (f' (ratio {row.ratio:.3g} vs {baseline})' if baseline else '')
              + (f' target {target}' if target else '')
              + ('' if met is None or not target else (': met' if met else ': NOT met')),
              flush=True)
        return row
