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

"""Leftovers: Fast DDS shared-memory files of dead participants, run dirs of killed runners."""

import fcntl
import os
import re
import signal
import subprocess
import sys
import time

import pytest

from actuator_bringup import cleanup
from actuator_bringup.cleanup import (clean_run_dirs, clean_shm, held_files, make_run_dir,
                                      process_start_ticks, run_dir_owner_alive, shm_groups)

SEGMENT = 'fastrtps_0123456789abcdef'
PORT = 'fastrtps_port7411'


def test_fast_dds_files_are_grouped_by_what_they_belong_to():
    names = [SEGMENT, SEGMENT + '_el', PORT, PORT + '_el', PORT + '_sl',
             'sem.' + PORT + '_mutex', 'fast_datasharing_01.0f_1.1.3', 'lttng-ust-wait-6',
             'sem.other_mutex', 'fastrtps_short', 'fastrtps_0123456789abcdef_xx']
    assert shm_groups(names) == {
        SEGMENT: [SEGMENT, SEGMENT + '_el'],
        PORT: [PORT, PORT + '_el', PORT + '_sl', 'sem.' + PORT + '_mutex'],
        'fast_datasharing_01.0f_1.1.3': ['fast_datasharing_01.0f_1.1.3']}


@pytest.fixture
def shm_dir():
    """Yield a private directory on /dev/shm (tmpfs, like Fast DDS's files), removed after."""
    import shutil
    import tempfile
    path = tempfile.mkdtemp(prefix='actuator_cleanup_test_', dir='/dev/shm')
    try:
        yield __import__('pathlib').Path(path)
    finally:
        shutil.rmtree(path, ignore_errors=True)


def _files(directory, *names, size=0):
    for name in names:
        (directory / name).write_bytes(b'\0' * size)


def test_a_segment_whose_lock_is_free_is_removed_and_a_locked_one_kept(shm_dir):
    dead, alive = 'fastrtps_00000000000000aa', 'fastrtps_00000000000000bb'
    _files(shm_dir, dead, dead + '_el', alive, alive + '_el', size=100)
    with open(shm_dir / (alive + '_el'), 'rb') as lock:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        dry = clean_shm(shm_dir, dry_run=True)
        assert sorted(dry.removed) == [dead, dead + '_el'] and (shm_dir / dead).exists()
        report = clean_shm(shm_dir)
    assert sorted(report.removed) == [dead, dead + '_el'] and report.freed_bytes == 200
    assert report.in_use == 1
    assert sorted(p.name for p in shm_dir.iterdir()) == [alive, alive + '_el']


def test_a_port_is_kept_while_a_process_maps_it_or_holds_its_listener_lock(shm_dir):
    import mmap
    _files(shm_dir, PORT, 'sem.' + PORT + '_mutex', size=4096)
    _files(shm_dir, PORT + '_el')
    with open(shm_dir / PORT, 'r+b') as port:
        view = mmap.mmap(port.fileno(), 4096)
    try:                                       # mapped, file closed: a writer's view of a port
        assert PORT in held_files(shm_dir)
        assert clean_shm(shm_dir).removed == []
    finally:
        view.close()
    with open(shm_dir / (PORT + '_el'), 'rb') as lock:
        fcntl.flock(lock, fcntl.LOCK_SH)     # a listener
        assert clean_shm(shm_dir).removed == []
    report = clean_shm(shm_dir)
    assert sorted(report.removed) == sorted([PORT, PORT + '_el', 'sem.' + PORT + '_mutex'])


def test_a_segment_without_its_lock_file_is_kept_while_it_is_open(shm_dir):
    _files(shm_dir, SEGMENT)
    with open(shm_dir / SEGMENT, 'rb'):
        assert clean_shm(shm_dir).removed == []
    assert clean_shm(shm_dir).removed == [SEGMENT]


def test_nothing_is_removed_when_the_locks_cannot_be_read(shm_dir, tmp_path):
    _files(shm_dir, SEGMENT, SEGMENT + '_el')
    report = clean_shm(shm_dir, locks=tmp_path / 'no_locks')
    assert report.removed == [] and report.failed
    assert (shm_dir / SEGMENT).exists()


PARTICIPANT = ('import rclpy, time\n'
               'rclpy.init()\n'
               'node = rclpy.create_node("leftover_probe")\n'
               'print("ready", flush=True)\n'
               'try:\n'
               '    time.sleep(60)\n'
               'except KeyboardInterrupt:\n'
               '    rclpy.try_shutdown()\n')


def locked_inodes(pid=None) -> set:
    """Inodes that a lock of `pid` (None: of any process) covers, from /proc/locks."""
    inodes = set()
    for line in open('/proc/locks').read().splitlines():
        fields = line.split()
        if '->' not in fields and len(fields) > 5 and (pid is None or fields[4] == str(pid)):
            inodes.add(int(fields[5].split(':')[2]))
    return inodes


def locked_files(pid=None, pattern=r'^fastrtps_(port\d+|[0-9a-z]{16})_el$') -> dict:
    """Fast DDS files whose _el lock `pid` (None: any process) holds: name -> inode of the lock."""
    inodes = locked_inodes(pid)
    found = {}
    for p in cleanup.SHM_DIR.iterdir():
        try:
            if re.match(pattern, p.name) and p.stat().st_ino in inodes:
                found[p.name[:-3]] = p.stat().st_ino
        except FileNotFoundError:       # another participant on this host removed it
            pass
    return found


def own_segments(pid, pattern=r'^fastrtps_[0-9a-z]{16}_el$'):
    """Fast DDS segments whose _el lock the process holds (/proc/locks names the pid)."""
    return sorted(locked_files(pid, pattern))


def own_ports(pid):
    """Fast DDS port files whose _el lock the process holds: the ports it listens on."""
    return own_segments(pid, r'^fastrtps_port\d+_el$')


@pytest.mark.process
def test_kill_9_a_participant_then_clean_removes_its_segment_only():
    procs = [subprocess.Popen([sys.executable, '-c', PARTICIPANT], stdout=subprocess.PIPE,
                              text=True) for _ in range(2)]
    try:
        for proc in procs:
            assert proc.stdout.readline().strip() == 'ready'
        victim, survivor = procs
        dead_segments, living_segments = own_segments(victim.pid), own_segments(survivor.pid)
        dead_ports = own_ports(victim.pid)
        assert dead_segments and living_segments    # one per SHM transport of the participant
        locked_before = locked_files()
        victim.send_signal(signal.SIGKILL)
        victim.wait(timeout=10)
        # SIGKILL leaves them; not asserted here: a runner starting meanwhile on this host,
        # or Fast DDS opening a port in any process, may remove a dead owner's segments
        # first (seen for the runner's test under colcon's parallel packages).
        start = time.perf_counter()
        report = clean_shm()
        took_s = time.perf_counter() - start
        for name in dead_segments:
            # Removed by this clean, or by a concurrent one that came first (a runner
            # started by another test or session on this host: the same cleaner).
            assert not (cleanup.SHM_DIR / name).exists(), (name, report.removed)
            assert not (cleanup.SHM_DIR / (name + '_el')).exists(), (name, report.removed)
        for name in living_segments:
            assert (cleanup.SHM_DIR / name).exists()
            assert (cleanup.SHM_DIR / (name + '_el')).exists()
        # Whatever a living participant locks stays: every file whose _el lock was held
        # before the kill and still is after the clean (by the same inode: a removed file
        # keeps its lock), the survivor's and those of other runs on this host. A segment
        # that is only mapped goes once its owner's lock is free (the survivor may still map
        # the dead one's, or another run's survivor a dead participant's, until its Fast DDS
        # watchdog lets go of them, as Fast DDS itself removes them).
        # (Asked of the report, not of the directory: other runs on this host start and
        # stop participants meanwhile, and those remove their own files.)
        locked_now = locked_inodes()
        kept = {name for name, inode in locked_before.items() if inode in locked_now} \
            - set(dead_segments) - set(dead_ports)
        kept_files = {f for name in kept for f in (name, name + '_el', f'sem.{name}_mutex')}
        assert set(living_segments) <= kept, (living_segments, kept)
        assert not kept_files & set(report.removed), kept_files & set(report.removed)
        assert survivor.poll() is None
        assert took_s < 10.0                    # a /proc scan; generous for a loaded machine
    finally:
        for proc in procs:
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
                try:
                    proc.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait()
            proc.stdout.close()


def _dead_pid():
    proc = subprocess.Popen(['true'])
    proc.wait()
    return proc.pid


def test_run_directories_of_gone_runners_are_removed(tmp_path):
    mine = make_run_dir('paper', parent=tmp_path)
    assert run_dir_owner_alive(mine) is True
    dead = tmp_path / f'{cleanup.RUN_DIR_PREFIX}{_dead_pid()}-123_paper_abc'
    # same pid, other start
    reused = tmp_path / f'{cleanup.RUN_DIR_PREFIX}{os.getpid()}-1_paper_def'
    foreign = tmp_path / 'experiment_paper_xyz'
    for path in (dead, reused, foreign):
        path.mkdir()
        (path / 'plant.log').write_text('log')
    assert clean_run_dirs(tmp_path) == sorted([dead, reused])
    assert mine.is_dir() and foreign.is_dir() and not dead.exists() and not reused.exists()
    assert run_dir_owner_alive(foreign) is None


def test_process_start_ticks():
    assert isinstance(process_start_ticks(os.getpid()), int)
    assert process_start_ticks(_dead_pid()) is None


def test_the_runners_start_note_names_what_it_removed(monkeypatch, tmp_path):
    """clean_leftovers' note: each kind of leftover removed, nothing when there was none."""
    from actuator_bringup.experiment import clean_leftovers
    monkeypatch.setattr(cleanup, 'clean_run_dirs', lambda: [tmp_path / 'a', tmp_path / 'b'])
    monkeypatch.setattr(cleanup, 'clean_shm', lambda: cleanup.ShmReport(
        removed=['fastrtps_x', 'fastrtps_x_el'], freed_bytes=2_500_000))
    assert clean_leftovers('at start') == (
        'experiment: at start: removed 2 Fast DDS shared-memory files of dead participants '
        '(2.5 MB) and 2 run directories of killed runners')
    monkeypatch.setattr(cleanup, 'clean_shm', lambda: cleanup.ShmReport())
    assert clean_leftovers('at start') == (
        'experiment: at start: removed 2 run directories of killed runners')
    monkeypatch.setattr(cleanup, 'clean_run_dirs', lambda: [])
    assert clean_leftovers('at start') == ''
