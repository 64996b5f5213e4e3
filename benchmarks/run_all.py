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

"""Run every benchmark of the project and rewrite docs/BENCHMARKS.md.

Usage (workspace sourced, e.g. via scripts/benchmarks.sh):
    python benchmarks/run_all.py [--only NAME ...] [--out docs/BENCHMARKS.md]
"""

import argparse
import datetime
import importlib.util
import os
import pathlib
import platform
import sys
import traceback

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from benchlib import Report  # noqa: E402


def _machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        with open('/proc/cpuinfo', encoding='utf-8') as stream:
            for line in stream:
                if line.startswith('model name'):
                    cpu = line.split(':', 1)[1].strip()
                    break
    except OSError:
        pass
    mem = ''
    try:
        pages = os.sysconf('SC_PHYS_PAGES') * os.sysconf('SC_PAGE_SIZE')
        mem = f', {pages / 2**30:.0f} GiB RAM'
    except (ValueError, OSError):
        pass
    return (f'{cpu}, {os.cpu_count()} cores{mem}; {platform.system()} {platform.release()}; '
            f'Python {platform.python_version()}')


def _fmt(value: float) -> str:
    return 'n/a' if value != value else f'{value:.4g}'


def write_markdown(report: Report, path: pathlib.Path, failures: list) -> None:
    lines = ['# Benchmarks', '',
             'Written by `scripts/benchmarks.sh` (`benchmarks/run_all.py`); do not edit by hand.',
             'Every ratio compares two figures measured in the same run.', '',
             f'- Date: {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC',
             f'- Machine: {_machine()}', '']
    sections = []
    for row in report.rows:
        if row.section not in sections:
            sections.append(row.section)
    for section in sections:
        lines += [f'## {section}', '',
                  '| metric | median | baseline (same run) | ratio | target | met |',
                  '|---|---|---|---|---|---|']
        for row in report.rows:
            if row.section != section:
                continue
            baseline = (f'{row.baseline}: {_fmt(row.baseline_value)} {row.unit}'
                        if row.baseline else '')
            met = '' if row.met is None else ('yes' if row.met else '**no**')
            lines.append(f'| {row.metric} | {_fmt(row.value)} {row.unit} | {baseline} | '
                         f'{_fmt(row.ratio) if row.baseline else ""} | {row.target} | {met} |')
        notes = [row.note for row in report.rows if row.section == section and row.note]
        lines += [''] + [f'- {note}' for note in notes] + ([''] if notes else [])
    if failures:
        lines += ['## Failed benchmarks', ''] + [f'- `{name}`: {err}' for name, err in failures]
        lines.append('')
    path.write_text('\n'.join(lines), encoding='utf-8')


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument('--only', nargs='*', default=None, help='run only these bench_<NAME>.py')
    parser.add_argument('--out', default=str(HERE.parent / 'docs' / 'BENCHMARKS.md'))
    args = parser.parse_args(argv)
    report, failures = Report(), []
    for path in sorted(HERE.glob('bench_*.py')):
        name = path.stem[len('bench_'):]
        if args.only and name not in args.only:
            continue
        print(f'== {name}', flush=True)
        spec = importlib.util.spec_from_file_location(path.stem, path)
        module = importlib.util.module_from_spec(spec)
        try:
            spec.loader.exec_module(module)
            module.run(report)
        except Exception as exc:  # one failing benchmark must not hide the others
            traceback.print_exc()
            failures.append((name, f'{type(exc).__name__}: {exc}'))
    write_markdown(report, pathlib.Path(args.out), failures)
    print(f'wrote {args.out}')
    return 1 if failures else 0


if __name__ == '__main__':
    sys.exit(main())
