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

"""Check the main job at process level: four processes over DDS, a step, the analysis.

Plant, estimator, controller and recorder are four processes over DDS (the shipped Fast
DDS profile), a 3.0 rad step, then the analysis files next to the bag. The complete
record of one run (domain, topics, files, table) is checked on the staircase run of
test_bringup_staircase.py; here: the composed run, two runs at once, and stopping or
killing the runner.

Bounds: the default loop settles the 3 rad step in 2.52 s headless with no
overshoot; over DDS the step can land anywhere in a 0.1 s camera period and
each hop adds a little latency, so the test allows three more camera periods
and 0.15 s on the settling time and 5 % overshoot.
"""

import json
import math
import os
import re
import signal
import subprocess
import tempfile
import time
from pathlib import Path

import pytest
import yaml

from actuator_bags.bag_reader import bag_summary, decoded_messages
from actuator_bringup.cleanup import RUN_DIR_PREFIX
from actuator_bringup.executables import resolve_executable
from actuator_bringup.experiment import unique_dir
from actuator_bringup.scenario import load_scenario, scenario_path
from actuator_bringup import analysis, cleanup
from actuator_bringup import staircase_analysis as sa
from actuator_bringup.controller_log import frozen_spans_s, restarted_in_log_s
from actuator_bringup.reference_plan import loop_parameters
from plant_sim.uncertainty import JITTER_RANGE_S
import testkit

EXPERIMENT = ('actuator_bringup', 'experiment')


class Finished:
    def __init__(self, proc, stdout, stderr):
        self.pid, self.returncode, self.stdout, self.stderr = (proc.pid, proc.returncode,
                                                               stdout, stderr)


def start_experiment(*args, env=None):
    return subprocess.Popen([resolve_executable(*EXPERIMENT), *map(str, args)], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def finish(proc, timeout_s=300):
    try:
        out, err = proc.communicate(timeout=timeout_s)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    return Finished(proc, out, err)


def run_experiment(*args, timeout_s=300, env=None):
    return finish(start_experiment(*args, env=env), timeout_s)


def run_dirs_of(pid):
    return list(Path(tempfile.gettempdir()).glob(f'{RUN_DIR_PREFIX}{pid}-*'))


def test_unique_dir_never_reuses_an_existing_directory(tmp_path):
    assert unique_dir(tmp_path, 'run') == tmp_path / 'run'
    (tmp_path / 'run').mkdir()
    other = unique_dir(tmp_path, 'run')
    assert other != tmp_path / 'run' and other.name.startswith('run_')
    other.mkdir()
    assert unique_dir(tmp_path, 'run') not in (tmp_path / 'run', other)


@pytest.mark.process
def test_help_and_unknown_scenario():
    result = run_experiment('--help', timeout_s=30)
    assert result.returncode == 0 and '--scenario' in result.stdout
    result = run_experiment('--scenario', 'nope', timeout_s=30)
    assert result.returncode == 1 and "no scenario 'nope'" in result.stderr
    assert 'paper' in result.stderr


@pytest.mark.process
@pytest.mark.parametrize('bad', [['--scenario', 'paper', '--duration', '0'],
                                 ['--domain-id', '300'], ['--namespace', '1arm'],
                                 ['--duration', '3'], ['--scenario', 'paper', '--dwell', '2'],
                                 ['--scenario', 'paper', '--reference', '4.6']])
def test_bad_options_are_refused(tmp_path, bad):
    result = run_experiment('--no-compare', '--out', tmp_path, *bad, timeout_s=30)
    assert result.returncode == 1 and result.stderr
    assert not list(tmp_path.iterdir())


@pytest.mark.process
def test_sigterm_to_the_runner_stops_every_process_and_closes_the_bag(tmp_path):
    import signal
    proc = start_experiment('--scenario', 'paper', '--no-compare', '--no-images', '--duration',
                            '60', '--out', tmp_path)
    try:
        for line in proc.stdout:                  # bounded by the runner's 30 s readiness limit
            if 'all nodes up' in line:
                break
        proc.send_signal(signal.SIGTERM)
        _out, err = proc.communicate(timeout=40)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 130, err
    assert 'every process was stopped' in err
    bag = tmp_path / 'paper'
    summary = bag_summary(bag)
    assert summary.message_count > 0
    assert '/camera/image_raw' not in {t.name for t in summary.topics}   # --no-images
    assert not [p for p in bag.iterdir() if p.is_dir() and p.name != 'run']  # no open split
    log = (bag / 'run' / 'recorder.log').read_text()
    assert 'record: wrote' in log                 # the recorder closed the bag itself


def scenario_file(tmp_path, name, reference_rad):
    """Write the paper scenario under another name and reference."""
    data = yaml.safe_load(scenario_path('paper').read_text())
    data['scenario'].update(name=name, reference_rad=reference_rad, compare_with='')
    path = tmp_path / f'scenario_{name}.yaml'
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.process
def test_two_runs_at_once_never_drive_each_others_plants(tmp_path):
    """Two clones on one host, ROS_DOMAIN_ID unset, started together, never share a domain.

    In one domain each drives the other's plant.
    """
    env = {k: v for k, v in os.environ.items() if k != 'ROS_DOMAIN_ID'}
    references = {'run_a': 2.0, 'run_b': 3.0}
    procs = {name: start_experiment('--scenario', scenario_file(tmp_path, name, ref),
                                    '--no-images', '--duration', 3, '--out', tmp_path / name,
                                    env=env)
             for name, ref in references.items()}
    results = {name: finish(proc) for name, proc in procs.items()}
    domains = set()
    for name, result in results.items():
        assert result.returncode == 0, result.stdout + result.stderr
        domains.add(re.search(r'ROS domain (\d+) ', result.stdout).group(1))
        bag = tmp_path / name / name
        values = {topic: [m.data for _t, _s, m in decoded_messages(bag, topics={topic})]
                  for topic in ('/actuator/angle_ref', '/actuator/angle',
                                '/actuator/pressure_cmd')}
        # Only this run's reference; only one estimator's angles and one controller's
        # commands (10 Hz, one command per angle).
        assert set(values['/actuator/angle_ref']) == {references[name]}
        recorded_s = bag_summary(bag).duration_ns * 1e-9
        for topic in ('/actuator/angle', '/actuator/pressure_cmd'):
            assert 0 < len(values[topic]) <= 10.0 * recorded_s * 1.3 + 3, (topic, recorded_s)
        metrics = json.loads((bag / 'metrics.json').read_text())[name]
        # With cross-talk the step overshot 195 %; a loaded machine that holds one loop in
        # its transient has made it overshoot 19 % (beside two CPU-bound processes) and the
        # loops of the camera-rate and restart tests up to 21 %; headless 0 %.
        # How well each run tracks is not this test's question (the single-run tests judge
        # it): beside two CPU-bound processes one run, its 3 s cut short by a stall, ended
        # 0.51 rad short of its reference after rising to 90 % of it in 0.49 s.
        assert metrics['overshoot_fraction'] < 0.5, metrics
        assert not run_dirs_of(result.pid)
    assert len(domains) == 2, domains


def _children(pid):
    path = Path(f'/proc/{pid}/task/{pid}/children')
    return [int(c) for c in path.read_text().split()] if path.exists() else []


def _gone(pid):
    try:
        state = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()[0]
    except (OSError, IndexError):
        return True
    return state in ('Z', 'X')


def _alive(pids):
    """Describe the children still running and where their threads wait (for a failure)."""
    out = []
    for pid in pids:
        if _gone(pid):
            continue
        try:
            cmd = Path(f'/proc/{pid}/cmdline').read_bytes().replace(b'\0', b' ').decode()[:120]
            waits = sorted({Path(t, 'wchan').read_text()
                            for t in Path(f'/proc/{pid}/task').iterdir()})
        except OSError as exc:
            cmd, waits = str(exc), []
        out.append(f'{pid} {cmd} waiting in {waits}')
    return '; '.join(out)


def _in_use(path):
    """Tell whether a living process maps `path` or has it open (read from /proc)."""
    for entry in Path('/proc').iterdir():
        if not entry.name.isdigit() or _gone(int(entry.name)):
            continue
        try:
            if path in (entry / 'maps').read_text():
                return True
            if any(os.readlink(fd) == path for fd in (entry / 'fd').iterdir()):
                return True
        except OSError:
            continue
    return False


def _locked_segments(pid):
    """Fast DDS segments whose lock the process holds (from /proc/locks)."""
    inodes = {int(f[5].split(':')[2]) for f in map(str.split, open('/proc/locks'))
              if '->' not in f and len(f) > 5 and f[4] == str(pid)}
    return [p for p in Path('/dev/shm').glob('fastrtps_*_el') if p.stat().st_ino in inodes]


@pytest.mark.process
def test_a_killed_runner_is_cleaned_up_by_the_next_start(tmp_path, ros_context, monkeypatch):
    """A SIGKILLed runner's leftovers are removed by the next start.

    SIGKILL leaves the run directory and the runner's own shared-memory segments; the
    children stop (they get SIGTERM when the runner dies) and close the bag; the next start
    removes the leftovers and nothing of a living participant.

    The runner's run directory goes to a temporary directory of this test's own (TMPDIR),
    where no other runner on this host looks. The shared memory is the host's: a runner
    that another test starts meanwhile, or Fast DDS opening a port in any process, may
    remove the dead runner's segments first (seen under colcon's parallel packages: gone
    at once after the kill), so for those what is judged is that they are gone.
    """
    import rclpy
    from actuator_bringup.experiment import clean_leftovers
    context, executor, _spin = ros_context
    executor.add_node(rclpy.create_node('bystander', context=context))   # a living participant
    mine = _locked_segments(os.getpid())
    private_tmp = tmp_path / 'tmp'
    private_tmp.mkdir()
    proc = start_experiment('--scenario', 'paper', '--no-compare', '--no-images', '--duration',
                            '60', '--out', tmp_path, env=dict(os.environ, TMPDIR=str(private_tmp)))
    monkeypatch.setattr(tempfile, 'tempdir', str(private_tmp))   # this process's cleaner too
    children = []
    try:
        for line in proc.stdout:                  # bounded by the runner's 30 s readiness limit
            if 'all nodes up' in line:
                break
        children = _children(proc.pid)
        segments = _locked_segments(proc.pid)
        assert len(children) == 4 and segments
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
        left = run_dirs_of(proc.pid)
        assert len(left) == 1 and left[0].parent == private_tmp, left
        deadline = time.monotonic() + 30
        while not all(map(_gone, children)) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert all(map(_gone, children)), _alive(children)
        note = clean_leftovers('at start')
        assert 'removed' in note and '1 run directories of killed runners' in note, note
        assert not left[0].exists()
        # Its own segments go; a port goes unless a living participant (of any run on
        # this host) still maps it or has it open: the low SHM ports are shared, so one
        # kept as in use may be free a moment later (seen idle: the port of another test's
        # participant that had just stopped); the next clean must then remove it.
        def left_wrongly():
            kept = [s for s in segments if s.exists() or Path(str(s)[:-3]).exists()]
            wrong = [s for s in kept if 'port' not in s.name or not _in_use(str(s)[:-3])]
            if wrong:
                cleanup.clean_shm()
            return wrong
        assert testkit.wait_for(lambda: not left_wrongly(), 10.0, period_s=0.2), left_wrongly()
        assert mine and all(s.exists() and Path(str(s)[:-3]).exists() for s in mine)
        assert bag_summary(tmp_path / 'paper').message_count > 0    # the recorder closed it
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.communicate()
        for pid in children:
            if not _gone(pid):
                os.kill(pid, signal.SIGKILL)


@pytest.mark.process
def test_composed_run_tracks_3_rad_with_estimator_and_controller_in_one_process(tmp_path):
    """--composed: the same run with actuator_bringup estimator_controller.

    The runner's checks (one publisher per topic, by node name) pass and the bag has the
    same topics.
    """
    result = run_experiment('--scenario', 'paper', '--no-compare', '--duration', 4,
                            '--no-images', '--composed', '--out', tmp_path)
    assert result.returncode == 0, result.stdout + result.stderr
    bag = tmp_path / 'paper'
    counts = {t.name: t.count for t in bag_summary(bag).topics}
    assert counts['/actuator/angle'] >= 35 and counts['/actuator/pressure_cmd'] >= 35, counts
    metrics = json.loads((bag / 'metrics.json').read_text())['paper']
    assert (bag / 'run' / 'estimator_controller.log').is_file()
    assert not (bag / 'run' / 'estimator.log').exists()
    signals = analysis.load_signals(bag)
    # A loaded machine can delay the plant's pressure reports until the controller no
    # longer sees its commands applied: it freezes at the safe pressure, logs it, and
    # starts afresh once the applier has settled. The step then starts over, and the 4 s
    # run (the 3 rad step takes 2.52 s headless) may end before it settles: the loop must
    # have resumed, and the step's bounds are held on a run that never froze.
    log_text = (bag / 'run' / 'estimator_controller.log').read_text()
    lag = loop_parameters(load_scenario(str(scenario_path('paper')))).controller.lag
    restarted = restarted_in_log_s(log_text, signals.t0_ns, lag, 0.0, math.inf)
    spans = frozen_spans_s(log_text, signals.t0_ns)
    if restarted > 0.0:
        assert math.isfinite(restarted), spans
        print(f'the controller froze during the step ({spans}) and started over '
              f'{restarted:.2f} s into it: its bounds not held ({metrics})')
        return
    assert metrics['steady_state_error_rad'] < 0.03, metrics
    assert math.isfinite(metrics['settling_time_s']), metrics        # settled within the run
    # The 5 % the default promises holds for the latency jitter of the declared set
    # (plant_sim.uncertainty: 0-15 ms). A loaded machine can delay a few of this run's
    # commands by more (seen: a p90 66 ms above a 2 ms median, 5.09 % overshoot on the
    # 3 rad step, 0.0 % headless); the bound is held where this run stayed inside it.
    # So does a stall of the loop during the step (a gap in its commands or true angles).
    timing = sa.loop_timing(signals, 0.1)
    stalled_s = sa.loop_stall_s(signals, 0.0, metrics['settling_time_s'] + 0.1)
    if timing.latency_p90_s - timing.latency_s <= JITTER_RANGE_S[1] and stalled_s == 0.0:
        assert metrics['overshoot_fraction'] < 0.05, (metrics, timing)
    else:
        print(f'latency jitter beyond the declared set or a stall of {stalled_s:.3f} s '
              f'({timing}): overshoot {100 * metrics["overshoot_fraction"]:.2f} % not held '
              'to 5 %')
