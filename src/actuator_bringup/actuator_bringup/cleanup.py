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

"""What experiments leave behind: Fast DDS shared-memory files and run directories (no rclpy).

Fast DDS (2.x, what Jazzy ships; read from eProsima/Fast-DDS
src/cpp/rtps/transport/shared_mem/SharedMemGlobal.hpp, SharedMemManager.hpp,
utils/shared_memory/Robust*Lock.hpp, DataSharing/*) keeps in /dev/shm:

- a segment per participant, `fastrtps_<16 hex>` (the shipped profile makes
  it 16 MB), and its lock `fastrtps_<16 hex>_el`, flock-ed by the owner from
  before the segment exists until it is removed;
- ports, `fastrtps_port<N>` (N the RTPS port number), the semaphore of the
  port `sem.fastrtps_port<N>_mutex`, and a listener lock
  `fastrtps_port<N>_el` (exclusive listener) or `_sl` (shared listeners),
  flock-ed while a listener has the port open; writers map the port too;
- data-sharing pools `fast_datasharing_<guid>` (mapped, no lock).

A participant killed by SIGKILL removes none of them. `fastdds shm clean`
deletes a group whose lock file is not locked. Here (`owner_alive`) the
locks are read from /proc/locks, without taking them (taking a lock to test
it, as the tool does, can make a participant that opens the port at that
moment fail): a segment whose `_el` is not locked is dead, as Fast DDS itself
decides; a port or data-sharing pool is dead only if, in addition, no living
process has any of its files open or mapped (/proc/<pid>/fd and maps), so a
port kept by a living writer, or a group without a lock file, is never
removed under a process that uses it. Locks are global, so segments of a
process in another PID namespace sharing this /dev/shm are safe; a lockless
port that only such a process maps is not visible in /proc.

Run directories: the runner keeps each run's logs and generated parameter
files in a temporary directory named after its own PID and start time
(`actuator_experiment_<pid>-<start>_<label>_*`), so the next runner can tell
a directory of a killed runner (PID gone or reused) from one in use.
"""

from __future__ import annotations

import os
import re
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

SHM_DIR = Path('/dev/shm')
RUN_DIR_PREFIX = 'actuator_experiment_'
_SEGMENT = re.compile(r'^(fastrtps|fastdds)_[0-9a-z]{16}$')
_PORT = re.compile(r'^(fastrtps|fastdds)_port\d{1,5}$')
_DATASHARING = re.compile(r'^fast_datasharing_\S+$')
_LOCK_SUFFIXES = ('_el', '_sl')
_RUN_DIR = re.compile(r'^' + RUN_DIR_PREFIX + r'(\d+)-(\d+)_')


@dataclass
class ShmReport:
    removed: list = field(default_factory=list)      # file names
    freed_bytes: int = 0
    in_use: int = 0                                  # groups kept: an owner is alive
    failed: list = field(default_factory=list)       # (name, reason)

    def summary(self) -> str:
        return (f'{len(self.removed)} stale Fast DDS shared-memory files removed '
                f'({self.freed_bytes / 1e6:.1f} MB), {self.in_use} in use kept'
                + (f', {len(self.failed)} could not be removed' if self.failed else ''))


def shm_groups(names) -> dict:
    """Fast DDS files grouped by what they belong to: base name -> [file names]."""
    groups = {}
    for name in names:
        base = name
        if name.startswith('sem.') and name.endswith('_mutex'):
            base = name[len('sem.'):-len('_mutex')]
            if not _PORT.match(base):
                continue
        else:
            for suffix in _LOCK_SUFFIXES:
                if name.endswith(suffix) and (_SEGMENT.match(name[:-3]) or _PORT.match(name[:-3])):
                    base = name[:-3]
                    break
            if not (_SEGMENT.match(base) or _PORT.match(base) or _DATASHARING.match(base)):
                continue
        groups.setdefault(base, []).append(name)
    return groups


def held_files(directory: Path = SHM_DIR, proc: Path = Path('/proc')) -> set:
    """Names of files in `directory` that a living process has open or mapped."""
    prefix = str(directory).rstrip('/') + '/'
    held = set()
    for entry in os.scandir(proc):
        if not entry.name.isdigit():
            continue
        try:
            with open(os.path.join(entry.path, 'maps'), 'rb') as maps:
                for line in maps:
                    i = line.find(prefix.encode())
                    if i >= 0:
                        path = line[i:].rstrip(b'\n').decode(errors='replace')
                        held.add(path[len(prefix):].removesuffix(' (deleted)'))
        except OSError:
            pass
        try:
            fds = list(os.scandir(os.path.join(entry.path, 'fd')))
        except OSError:
            continue
        for fd in fds:
            try:
                target = os.readlink(fd.path)
            except OSError:
                continue
            if target.startswith(prefix):
                held.add(target[len(prefix):])
    return held


def locked_inodes(locks: Path = Path('/proc/locks')) -> set | None:
    """(major, minor, inode) of every file that holds or awaits a lock; None if unreadable."""
    found = set()
    try:
        lines = Path(locks).read_text().splitlines()
    except OSError:
        return None
    for line in lines:
        for token in line.split():
            parts = token.split(':')
            if len(parts) == 3 and all(parts):
                try:
                    found.add((int(parts[0], 16), int(parts[1], 16), int(parts[2])))
                except ValueError:
                    continue
                break
    return found


def _inode_key(stat) -> tuple:
    return os.major(stat.st_dev), os.minor(stat.st_dev), stat.st_ino


def owner_alive(base: str, present: dict, held: set, locked: set) -> bool:
    """Whether a group of Fast DDS files (base -> {name: os.stat_result}) has a living owner.

    A lock of the group held (or awaited) means alive. A segment with its `_el`
    lock file and no lock on it is dead (Fast DDS's own rule: the owner holds
    the lock for the segment's whole life; readers that still map it unmap it
    when they see the lock gone). Anything else (ports, data-sharing pools,
    files without their lock) is alive while a process has a file of it open
    or mapped.
    """
    if any(_inode_key(s) in locked for s in present.values()):
        return True
    if _SEGMENT.match(base) and base in present and base + '_el' in present:
        return False
    return any(name in held for name in present)


def clean_shm(directory: Path = SHM_DIR, proc: Path = Path('/proc'),
              locks: Path = Path('/proc/locks'), dry_run: bool = False) -> ShmReport:
    """Remove the Fast DDS shared-memory files in `directory` whose owners are all gone.

    Nothing is removed if /proc/locks cannot be read (no way to tell a living
    owner). dry_run: report what would be removed.
    """
    report = ShmReport()
    directory = Path(directory)
    try:
        names = [p.name for p in directory.iterdir()]
    except OSError as exc:
        report.failed.append((str(directory), str(exc)))
        return report
    groups = shm_groups(names)
    if not groups:
        return report
    held = held_files(directory, proc)
    for base, members in sorted(groups.items()):
        present = {}
        for member in members:
            try:
                present[member] = os.stat(directory / member)
            except FileNotFoundError:
                continue
        # The locks are read after the processes and the files, so that a group
        # opened in between shows up as locked or held.
        locked = locked_inodes(locks)
        if locked is None:
            report.failed.append((str(locks), 'unreadable: cannot tell living owners'))
            return report
        if owner_alive(base, present, held, locked):
            report.in_use += 1
            continue
        for member, stat in present.items():
            try:
                if not dry_run:
                    os.unlink(directory / member)
            except FileNotFoundError:
                continue
            except OSError as exc:
                report.failed.append((member, str(exc)))
                continue
            report.removed.append(member)
            report.freed_bytes += stat.st_size
    return report


def process_start_ticks(pid: int, proc: Path = Path('/proc')) -> int | None:
    """Start time of a process (clock ticks since boot, /proc/<pid>/stat field 22).

    None if the process is gone.
    """
    try:
        text = (proc / str(pid) / 'stat').read_text()
    except OSError:
        return None
    fields = text[text.rfind(')') + 2:].split()     # the name in (...) may hold spaces
    try:
        return int(fields[19])
    except (IndexError, ValueError):
        return None


def make_run_dir(label: str, parent: Path | None = None) -> Path:
    """Create a new temporary run directory that names its owner (this process)."""
    pid = os.getpid()
    start = process_start_ticks(pid) or 0
    return Path(tempfile.mkdtemp(prefix=f'{RUN_DIR_PREFIX}{pid}-{start}_{label}_',
                                 dir=parent))


def run_dir_owner_alive(path: Path, proc: Path = Path('/proc')) -> bool | None:
    """True/False for a run directory of a living/dead runner; None if not one of ours."""
    match = _RUN_DIR.match(Path(path).name)
    if not match:
        return None
    pid, start = int(match.group(1)), int(match.group(2))
    return process_start_ticks(pid, proc) == start


def clean_run_dirs(parent: Path | None = None, proc: Path = Path('/proc')) -> list:
    """Remove the run directories of runners that are gone; returns what was removed."""
    parent = Path(parent or tempfile.gettempdir())
    removed = []
    for path in sorted(parent.glob(RUN_DIR_PREFIX + '*')):
        if path.is_dir() and run_dir_owner_alive(path, proc) is False:
            shutil.rmtree(path, ignore_errors=True)
            if not path.exists():
                removed.append(path)
    return removed
