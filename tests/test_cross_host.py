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

"""The closed loop split over three simulated hosts.

Plant (with its camera) on host `plant`; estimator and controller on host
`control`; recorder and the experiment driver (reference) on host `recorder`:
three network namespaces on one bridge (benchmarks/benchlib/netns_hosts.py), DDS over UDP
between them with the shipped Fast DDS profile, the real executables started as
the experiment runner starts them (actuator_bringup.experiment.node_commands,
record_command) and the runner's own node driving the step (runner_node).
A witness process on each publishing host subscribes there (reliable, keep-all)
and keeps every message its publishers sent; the bag must hold all of them from
its first message on.

Bounds: those of the one-host experiment test
(src/actuator_bringup/test/test_bringup_experiment.py): the controller promises
the default loop settles the 3 rad step from rest in 2.52 s headless with no
overshoot (docs/controller.md section 0); over DDS three more camera periods
(+ 0.15 s) and 5 % overshoot.
"""

import json
import math
import pathlib
import signal
import sys
import time

import pytest

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / 'benchmarks'))   # benchlib: shared with the benchmarks

from benchlib import netns_hosts  # noqa: E402
from benchlib.netns_hosts import HostsUnavailable, SimulatedHosts  # noqa: E402
from testkit import wait_for  # noqa: E402
from actuator_bringup import staircase_analysis as sa  # noqa: E402
from plant_sim.uncertainty import JITTER_RANGE_S  # noqa: E402
from netns_roles import READY_TIMEOUT_S, message_key  # noqa: E402

from actuator_ros_utils.topics import (ANGLE, ANGLE_REF, ANGLE_TRUE, CONTRACT_TOPICS,  # noqa: E402
                                       IMAGE, PRESSURE_CMD, PRESSURE_TRUE)

ROLES = HERE / 'netns_roles.py'
REFERENCE_RAD = 3.0
DURATION_S = 5.0
PLANT_TOPICS = (IMAGE, ANGLE_TRUE, PRESSURE_TRUE)
CONTROL_TOPICS = (ANGLE, PRESSURE_CMD)
HOSTS = ('plant', 'control', 'recorder')
#: The bag's last 0.5 s before the publishers are frozen is not compared: what was
#: being published then may have reached the recorder before the witness.
TAIL_NS = 500_000_000
WITNESS_MISSES = 2
PLACEMENT = {'plant': 'plant', 'estimator': 'control', 'controller': 'control'}


# -- the bag against what was sent (pure) -------------------------------------------------
def missing_from_bag(sent, recorded, until_ns=None):
    """Compare one topic's messages: (missing, unknown) counts.

    sent, recorded: [(receive time ns, key)] in arrival order, one publisher.
    until_ns: compare only bag messages received before it (a publisher stopped
    half-way through one publish can have reached the recorder but not yet the
    witness).
    Reliable delivery keeps the order, so the bag must be the sent sequence from
    the message matching its first one up to its last one. missing: sent
    messages skipped in that span; unknown: bag messages not found among those
    sent. The first bag message may match several sent ones (a constant signal
    before the step); the alignment with the fewest discrepancies is used, the
    nearest in time among equals, so a loss inside a run of equal messages goes
    unseen (nothing can tell it from a later start).
    """
    if until_ns is not None:
        recorded = [m for m in recorded if m[0] < until_ns]
    if not recorded:
        return 0, 0
    starts = [i for i, (_t, key) in enumerate(sent) if key == recorded[0][1]]
    if not starts:
        return 0, len(recorded)
    return min((_walk(sent, recorded, i), abs(sent[i][0] - recorded[0][0])) for i in starts)[0]


def _walk(sent, recorded, j):
    missing = unknown = 0
    for _t, key in recorded:
        k = j
        while k < len(sent) and sent[k][1] != key:
            k += 1
        if k == len(sent):
            unknown += 1
            continue
        missing += k - j
        j = k + 1
    return missing, unknown


@pytest.mark.parametrize('sent, recorded, expected', [
    ([(0, 'a'), (1, 'b'), (2, 'c')], [(5, 'a'), (6, 'b'), (7, 'c')], (0, 0)),
    ([(0, 'a'), (1, 'b'), (2, 'c'), (3, 'd')], [(5, 'b'), (6, 'c')], (0, 0)),  # late, early stop
    ([(0, 'a'), (1, 'b'), (2, 'c'), (3, 'd')], [(5, 'a'), (6, 'c'), (7, 'd')], (1, 0)),
    ([(0, 'a'), (1, 'b'), (2, 'c')], [(5, 'a'), (6, 'x'), (7, 'c')], (1, 1)),
    ([(0, 'z'), (100, 'z'), (200, 'a'), (300, 'z')], [(210, 'z'), (310, 'a')], (0, 0)),
    ([(0, 'z'), (100, 'z'), (200, 'a'), (300, 'b')], [(90, 'z'), (305, 'b')], (1, 0)),
    ([(0, 'z'), (100, 'z'), (200, 'z'), (300, 'a')], [(5, 'z'), (305, 'a')], (0, 0)),  # unseen
    ([(0, 'a')], [], (0, 0)),
])
def test_missing_from_bag(sent, recorded, expected):
    assert missing_from_bag(sent, recorded) == expected


def test_missing_from_bag_ignores_what_arrived_after_until():
    sent, recorded = [(0, 'a'), (1, 'b')], [(5, 'a'), (6, 'b'), (7, 'x')]
    assert missing_from_bag(sent, recorded) == (0, 1)
    assert missing_from_bag(sent, recorded, until_ns=7) == (0, 0)


# -- the harness itself: names, failure mid-way, crashed earlier runs ---------------------
def _skip_if_unavailable():
    reason = netns_hosts.unavailable_reason()
    if reason:
        pytest.skip(f'cross-host harness cannot run: {reason}')


def _started_or_skip(hosts):
    _skip_if_unavailable()
    try:
        return hosts.start()
    except HostsUnavailable as exc:
        pytest.skip(f'cross-host harness cannot run: {exc}')


def test_name_parsing_and_owner_liveness():
    import os
    pid = os.getpid()
    ticks = netns_hosts.process_start_ticks(pid)
    name = f'{netns_hosts.PREFIX}-{pid}-{ticks}-7-plant'
    assert netns_hosts.parse_name(name) == (pid, ticks, 7, 'plant')
    assert netns_hosts.parse_name('acthost-1-2-plant') is None
    assert netns_hosts.parse_name('other-1-2-3-plant') is None
    assert netns_hosts.owner_alive(pid, ticks)
    assert not netns_hosts.owner_alive(pid, ticks + 1)      # same pid, another process


def test_a_failure_mid_way_leaves_nothing(monkeypatch):
    hosts = SimulatedHosts(HOSTS)
    real_ip = SimulatedHosts._ip
    calls = []

    def failing_ip(self, *args):
        calls.append(args)
        if len(calls) == 6:         # after the switch and the first host's veth exist
            raise netns_hosts.HostsError('injected failure')
        real_ip(self, *args)
    _skip_if_unavailable()
    monkeypatch.setattr(SimulatedHosts, '_ip', failing_ip)
    try:
        with pytest.raises(netns_hosts.HostsError, match='injected'):
            hosts.start()
    except HostsUnavailable as exc:
        pytest.skip(f'cross-host harness cannot run: {exc}')
    assert len(hosts.inodes) == 2           # switch and one host had been made
    assert hosts.leftovers() == {'namespaces': [], 'processes': []}


def test_processes_and_namespaces_go_when_the_body_fails():
    import subprocess
    _skip_if_unavailable()
    hosts = SimulatedHosts(['a', 'b'])
    sleeper = None
    try:
        with pytest.raises(RuntimeError, match='body failed'):
            with hosts:
                sleeper = subprocess.Popen(hosts.command('a', ['sleep', '60']))
                raise RuntimeError('body failed')
    except HostsUnavailable as exc:
        pytest.skip(f'cross-host harness cannot run: {exc}')
    finally:
        if sleeper is not None:
            sleeper.wait(timeout=10)      # killed by the harness, reaped here
    assert sleeper.returncode is not None and sleeper.returncode != 0
    assert hosts.leftovers() == {'namespaces': [], 'processes': []}


def test_leftovers_of_a_crashed_run_are_removed_and_live_ones_kept():
    import subprocess
    alive = SimulatedHosts(['x'])           # another live run's namespaces
    _started_or_skip(alive)
    # a crashed run: its owner (a child that has exited) no longer runs, and a
    # process it started still runs in its namespace
    child = subprocess.Popen(['sleep', '0'])
    ticks = netns_hosts.process_start_ticks(child.pid)
    child.wait()
    stale = f'{netns_hosts.PREFIX}-{child.pid}-{ticks}-0-plant'
    orphan = None
    try:
        subprocess.run(['ip', 'netns', 'add', stale], check=True, capture_output=True)
        orphan = subprocess.Popen(['ip', 'netns', 'exec', stale, 'sleep', '60'])
        assert wait_for(lambda: orphan.pid in netns_hosts.pids_in_namespace(stale),
                                      10.0)
        with SimulatedHosts(['y']) as hosts:
            assert stale in hosts.removed_leftovers
            assert stale not in netns_hosts.list_namespaces()
            assert orphan.wait(timeout=10) != 0          # killed with its namespace
            assert alive.namespace('x') in netns_hosts.list_namespaces()
    finally:
        alive.stop()
        netns_hosts.delete_namespaces([stale])
        if orphan is not None and orphan.poll() is None:
            orphan.kill()
            orphan.wait()
    assert not [n for n in netns_hosts.list_namespaces() if n in (stale, alive.namespace('x'))]


# -- the closed loop over three hosts ------------------------------------------------------
def _cross_host_env():
    import os
    from actuator_bringup.experiment import experiment_environment
    # the session's domain id (conftest.py) and the shipped profile
    env = experiment_environment(int(os.environ['ROS_DOMAIN_ID']))
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'SUBNET'   # the hosts' private bridge only
    return env


def _run_loop(hosts, tmp: pathlib.Path) -> dict:
    """Run the paper scenario over the hosts; returns what the checks need."""
    from actuator_bringup.experiment import node_commands, record_command
    from actuator_bringup.processes import ManagedProcess, stop_all
    from testkit import wait_for_output
    from actuator_bringup.scenario import load_scenario
    env = _cross_host_env()
    scenario = load_scenario('paper')
    commands = node_commands(scenario, tmp)
    bag = tmp / 'bag'
    witnesses, procs = [], []
    snmp_before = {h: hosts.snmp(h) for h in HOSTS}

    def start(name, host, argv):
        proc = ManagedProcess(name, hosts.command(host, argv), env, tmp / f'{name}.log')
        procs.append(proc)
        return proc

    try:
        for host, topics in (('plant', PLANT_TOPICS), ('control', CONTROL_TOPICS)):
            witnesses.append(start(f'witness_{host}', host, [
                sys.executable, ROLES, 'witness', tmp / f'sent_{host}.json', *topics]))
        nodes = [start(name, PLACEMENT[name], commands[name]) for name in PLACEMENT]
        driver = start('driver', 'recorder', [      # it waits for the recorder
            sys.executable, ROLES, 'driver', tmp / 'driver.json', REFERENCE_RAD, DURATION_S,
            *CONTRACT_TOPICS])
        # The recorder starts once the witnesses receive, so they hold what it can get.
        for proc in witnesses:
            assert wait_for_output(proc, 'witness: receiving', 30.0), (
                f'{proc.name}: {proc.log_tail()}' + ''.join(
                    f'\n--- {p.name}\n{p.log_tail(5)}' for p in nodes))
        recorder = start('recorder', 'recorder', record_command(scenario, bag, 'mcap'))
        driver.proc.wait(timeout=READY_TIMEOUT_S + DURATION_S + 15.0)
        assert driver.proc.returncode == 0, driver.log_tail() + ''.join(
            f'\n--- {p.name}\n{p.log_tail(5)}' for p in nodes + [recorder])
        dead = [p.name for p in nodes if not p.running()]
        assert not dead, f'{dead} died during the run'
        # Freeze the publishers (no shutdown half-way through a tick), so the recorder
        # finds the link quiet and closes the bag, then the witnesses, which must
        # outlive it; then let the nodes shut down.
        frozen_ns = time.time_ns()          # the clock of the bag's receive times
        for proc in nodes:
            proc.proc.send_signal(signal.SIGSTOP)
        results = stop_all([recorder], sigint_timeout_s=15.0)
        results.update(stop_all(witnesses))
        for proc in nodes:
            proc.proc.send_signal(signal.SIGCONT)
        results.update(stop_all(nodes))
        assert results['recorder'][0] == 0, recorder.log_tail()
    finally:
        for proc in procs:
            if proc.running():
                proc.proc.send_signal(signal.SIGCONT)    # a frozen one cannot stop
        stop_all(procs)
    snmp = {h: {k: v - snmp_before[h].get(k, 0) for k, v in hosts.snmp(h).items()}
            for h in HOSTS}
    sent = {}
    for host in ('plant', 'control'):
        sent.update(json.loads((tmp / f'sent_{host}.json').read_text()))
    return {'bag': bag, 'sent': sent, 'snmp': snmp, 'frozen_ns': frozen_ns,
            'driver': json.loads((tmp / 'driver.json').read_text())}


def _recorded(bag) -> dict:
    from actuator_bags.bag_reader import raw_messages
    recorded = {}
    for msg in raw_messages(bag):
        recorded.setdefault(msg.topic, []).append((msg.timestamp_ns, message_key(msg.data)))
    return recorded


def _udp_drops(snmp) -> str:
    return ', '.join(f'{h}: {c.get("Udp:RcvbufErrors", 0)}' for h, c in snmp.items())


@pytest.fixture
def three_hosts(request):
    hosts = _started_or_skip(SimulatedHosts(HOSTS, qdisc=getattr(request, 'param', None)))
    try:
        yield hosts
    finally:
        hosts.stop()
        assert hosts.leftovers() == {'namespaces': [], 'processes': []}


@pytest.mark.process
def test_closed_loop_over_three_hosts_tracks_and_records_everything(three_hosts, tmp_path):
    from actuator_bringup import analysis
    run = _run_loop(three_hosts, tmp_path)
    recorded = _recorded(run['bag'])
    drops = _udp_drops(run['snmp'])
    # 1. every message the recorder host could receive is in the bag
    for topic, sent in run['sent'].items():
        got = recorded.get(topic, [])
        assert len(got) >= 0.8 * 10.0 * DURATION_S, f'{topic}: only {len(got)} recorded'
        missing, unknown = missing_from_bag(sent, got, run['frozen_ns'] - TAIL_NS)
        # unknown: in the bag, not seen by the witness, which can miss a sample when it
        # stalls longer than the publisher's history (2 frames); a loss shows as missing.
        assert missing == 0 and unknown <= WITNESS_MISSES, (
            f'{topic}: {missing} sent messages missing from the bag, {unknown} unknown '
            f'({len(got)} recorded, {len(sent)} sent; UDP receive-buffer drops {drops})')
    assert len(recorded['/' + ANGLE_REF]) == run['driver']['published']
    # 2. the estimator got (nearly) every frame: one estimate per frame, counted while
    #    the recorder had both topics
    estimates = [t for t, _key in recorded['/' + ANGLE]]
    frames = [t for t, _key in recorded['/' + IMAGE]
              if estimates[0] <= t <= estimates[-1]]
    assert len(estimates) >= 0.9 * len(frames), (
        f'estimator got {len(estimates)} of {len(frames)} frames across hosts '
        f'(UDP receive-buffer drops {drops})')
    # 3. the loop tracks the step as on one host
    signals = analysis.load_signals(run['bag'])
    metrics = analysis.run_metrics(signals, REFERENCE_RAD)
    detail = f'{metrics}; {len(estimates)} estimates of {len(frames)} frames; UDP drops {drops}'
    assert metrics.steady_state_error_rad < 0.03, detail
    # As on one host (test_bringup_experiment.py): the 5 % the default promises holds for
    # the latency jitter of the declared set (plant_sim.uncertainty: 0-15 ms); a loaded
    # machine that delayed the loop by more, or held it during the step (a gap in its
    # commands or true angles), is reported, not judged. The settling moves by the stall.
    timing = sa.loop_timing(signals, 0.1)
    end_s = metrics.settling_time_s if math.isfinite(metrics.settling_time_s) else DURATION_S
    stalled_s = sa.loop_stall_s(signals, 0.0, end_s + 0.1)
    if timing.latency_p90_s - timing.latency_s <= JITTER_RANGE_S[1] and stalled_s == 0.0:
        assert metrics.overshoot_fraction < 0.05, (detail, timing)
    else:
        print(f'latency jitter beyond the declared set or a stall of {stalled_s:.3f} s '
              f'({timing.describe()}): overshoot {100 * metrics.overshoot_fraction:.2f} % '
              'not held to 5 %')
    assert metrics.settling_time_s < 2.52 + 3 * 0.1 + 0.15 + stalled_s, (detail, stalled_s)
    assert metrics.peak_pressure_pa <= 60e3, detail


NETEM = ('netem', 'delay', '2ms', 'loss', '1%')


@pytest.mark.process
@pytest.mark.parametrize('three_hosts', [NETEM], indirect=True, ids=['netem'])
def test_closed_loop_over_a_lossy_link_stays_safe_and_records_the_state(three_hosts, tmp_path):
    """2 ms delay and 1 % packet loss on every host's link (where `tc netem` exists).

    Tracking is not expected here: a raw frame is ~630 IP packets, so a
    best-effort subscriber gets a whole one with probability 0.99**630 = 0.2 %.
    What must hold: reliable repair keeps every state message (one packet each) in
    the bag, and the commanded pressure stays in the safe range.
    """
    from actuator_bringup import analysis
    run = _run_loop(three_hosts, tmp_path)
    recorded = _recorded(run['bag'])
    for topic, sent in run['sent'].items():
        if topic == '/' + IMAGE:
            continue
        assert recorded.get(topic), f'{topic}: nothing recorded'
        missing, unknown = missing_from_bag(sent, recorded[topic], run['frozen_ns'] - TAIL_NS)
        assert missing == 0 and unknown <= WITNESS_MISSES, (topic, missing, unknown)
    assert len(recorded['/' + ANGLE_REF]) == run['driver']['published']
    metrics = analysis.run_metrics(analysis.load_signals(run['bag']), REFERENCE_RAD)
    assert metrics.peak_pressure_pa <= 60e3
