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

Without --only the file is rewritten from this run alone; with --only the
sections of the benchmarks that ran replace their former versions and the
other sections stay, each with the date it was measured.
"""

import argparse
import datetime
import importlib.util
import os
import pathlib
import platform
import re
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


def _render_section(report: Report, section: str, stamp: str) -> list:
    """Return the markdown lines of one section of this run: its table, notes and texts."""
    lines = [f'## {section}', '', f'Measured {stamp} UTC on {_machine()}.', '']
    rows = [row for row in report.rows if row.section == section]
    if rows:
        lines += ['| metric | median | baseline (same run) | ratio | target | met |',
                  '|---|---|---|---|---|---|']
        for row in rows:
            baseline = (f'{row.baseline}: {_fmt(row.baseline_value)} {row.unit}'
                        if row.baseline else '')
            met = '' if row.met is None else ('yes' if row.met else '**no**')
            lines.append(f'| {row.metric} | {_fmt(row.value)} {row.unit} | {baseline} | '
                         f'{_fmt(row.ratio) if row.baseline else ""} | {row.target} | {met} |')
        notes = [row.note for row in rows if row.note]
        lines += [''] + [f'- {note}' for note in notes] + ([''] if notes else [])
    for name, markdown in report.texts:
        if name == section:
            lines += markdown.split('\n') + ['']
    return lines


def parse_sections(text: str) -> list:
    """Split a BENCHMARKS.md into [(section name, lines)] in file order.

    A section written before sections carried their own date and machine gets
    the file's former `- Date:` and `- Machine:` lines in its `Measured ...`
    line, so that every kept figure still says when and where it was measured.
    """
    date = re.search(r'^- Date: (.+?) UTC$', text, re.MULTILINE)
    machine = re.search(r'^- Machine: (.+)$', text, re.MULTILINE)
    sections, current = [], None
    for line in text.split('\n'):
        if line.startswith('## '):
            current = (line[3:].strip(), [line])
            sections.append(current)
        elif current is not None:
            current[1].append(line)
    for name, lines in sections:
        if date and not any(line.startswith('Measured ') for line in lines[:4]):
            lines[1:1] = ['', f'Measured {date.group(1)} UTC.']
        for i, line in enumerate(lines[:4]):   # the machine of a file that named one
            if line.startswith('Measured ') and ' on ' not in line and machine:
                lines[i] = f'{line[:-1]} on {machine.group(1)}.'
        while lines and not lines[-1].strip():
            lines.pop()
        lines.append('')
    return [(name, lines) for name, lines in sections if name != 'Failed benchmarks']


def write_markdown(report: Report, path: pathlib.Path, failures: list,
                   keep_others: bool = False) -> None:
    """Write the run's sections to path; with keep_others, keep the file's other sections.

    Sections of this run replace the same-named sections in place; new ones are
    appended. Each section says when it was measured, and each ratio compares
    figures of one run.
    """
    stamp = f'{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M}'
    fresh = {name: _render_section(report, name, stamp) for name in report.sections()}
    kept = parse_sections(path.read_text(encoding='utf-8')) if keep_others and path.exists() \
        else []
    body, done = [], set()
    for name, lines in kept:
        body += fresh.get(name, lines)
        done.add(name)
    for name in report.sections():
        if name not in done:
            body += fresh[name]
    lines = ['# Benchmarks', '',
             'Written by `scripts/benchmarks.sh` (`benchmarks/run_all.py`); do not edit by hand.',
             '`--only NAME ...` reruns some benchmarks and keeps the other sections. Every',
             'section says when it was measured; every ratio compares two figures measured',
             'in the same run.', '',
             ] + body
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
    write_markdown(report, pathlib.Path(args.out), failures, keep_others=bool(args.only))
    print(f'wrote {args.out}')
    return 1 if failures else 0


if __name__ == '__main__':
    sys.exit(main())
