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

"""Safety limits that no parameter, restart or tool can lift (docs/safety.md, section 6).

Two closed loops over real processes, each in a namespace of its own:

- `sim`: plant, estimator and controller with their defaults.
- `bench`: the same with the regulator driver (dry_run) between controller and plant, as on
  the bench: the plant takes what the regulator sends (actuator/pressure_out) as its command.

The probe publishes the 3.0 rad reference as the experiment runner does and records what the
nodes publish. The figures measured are printed (pytest -s).
"""

import contextlib
import math
import pathlib
import signal
import sys
import time

import pytest
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.parameter import Parameter, parameter_value_to_python
from rclpy.parameter_client import AsyncParameterClient
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Image
from std_msgs.msg import Empty, Float64, UInt64

from actuator_bringup.staircase_analysis import stall_s
from actuator_model.limits import NOMINAL_RATED_PRESSURE_PA
from actuator_ros_utils import stop_signals, topics
from actuator_ros_utils.qos import (CLOCK_PUB_QOS, IMAGE_PUB_QOS, REFERENCE_PUB_QOS,
                                   STATE_PUB_QOS)

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from fault_graph import (PROBE_QOS, RELIABLE_PROBE_QOS, NodeProcess, Probe,  # noqa: E402
                         node_argv, stop_all)
from testkit import send_until  # noqa: E402

pytestmark = pytest.mark.process

REFERENCE_RAD = 3.0
REFERENCE_REPEAT_S = 0.5
TRACK_BAND_RAD = 0.05
TRACK_SAMPLES = 10
#: the acceptance: the peak angle after a restart within 5 % of the reference
PEAK_FRACTION = 1.05


def _statuses(msg):
    return {s.name: {kv.key: kv.value for kv in s.values} for s in msg.status}


class Loop:
    """A closed loop in namespace `ns`; nodes -> (package, executable, extra ROS arguments)."""

    def __init__(self, probe, log_dir, ns, nodes):
        self.probe, self.ns = probe, ns
        record = probe.record
        self.truth = record(Float64, f'{ns}/{topics.ANGLE_TRUE}')
        self.chamber = record(Float64, f'{ns}/{topics.PRESSURE_TRUE}')
        self.commands = record(Float64, f'{ns}/{topics.PRESSURE_CMD}')
        self.angles = record(Float64, f'{ns}/{topics.ANGLE}')
        self.diagnostics = record(DiagnosticArray, topics.DIAGNOSTICS, value=_statuses)
        reference = probe.publisher(Float64, f'{ns}/{topics.ANGLE_REF}', REFERENCE_PUB_QOS)
        self.reference_rad = REFERENCE_RAD

        def send_reference():
            reference.publish(Float64(data=self.reference_rad))
        send_reference()
        probe.timer(REFERENCE_REPEAT_S, send_reference)
        self.nodes = {name: NodeProcess(f'{ns.strip("/")}_{name}',
                                        node_argv(package, exe, '-r', f'__ns:={ns}', *extra),
                                        log_dir)
                      for name, (package, exe, extra) in nodes.items()}

    def tracking(self) -> bool:
        started_s = max(n.started_s for n in self.nodes.values())
        recent = self.truth[-TRACK_SAMPLES:]
        return (len(recent) == TRACK_SAMPLES and recent[0][0] > started_s
                and all(abs(v - self.reference_rad) <= TRACK_BAND_RAD for _, v in recent)
                and bool(self.commands) and self.commands[-1][0] > recent[-1][0] - 0.5)

    def ensure_tracking(self, timeout_s=60.0) -> None:
        for node in self.nodes.values():
            if not node.alive:
                node.start()
        tracked = self.probe.spin_until(lambda: self.tracking() or not all(
            n.alive for n in self.nodes.values()), timeout_s) and self.tracking()
        if not tracked:
            self._xfail_if_frames_never_reached_the_estimator(timeout_s)
        assert tracked, (f'no tracking: truth {self.truth.values()[-5:]}, commands '
                         f'{self.commands.values()[-5:]}, angles {self.angles.values()[-5:]}; '
                         + self.outputs())

    def _xfail_if_frames_never_reached_the_estimator(self, timeout_s: float) -> None:
        """Tell a transport that lost a restarted process's messages from a fault of ours.

        Seen once in about 20 loaded runs: after the plant's SIGKILL and restart its true
        angles reached the probe for 60 s, the estimator and the controller ran, and not
        one angle followed, so the controller never resumed. Fast DDS's shared-memory
        transport can stop delivering after a participant on the host is SIGKILLed
        (eProsima/Fast-DDS#5469, open, seen under CPU stress). Where the plant publishes
        and the estimator, alive, publishes no angle after the restart, the chain broke in
        the transport between two processes that did nothing wrong: the test cannot judge
        the controller and says so (xfail with the figures). An estimator whose angles
        arrive but a controller that does not command on them fails the test.

        The same on the other link (seen once, the test alone beside two CPU-bound
        processes): the controller commanded on the restarted plant's angles, the probe
        received those commands, and the plant's true angle stayed at 0 rad for 60 s. Where
        the plant, alive, counts none of them in its /diagnostics, they did not reach it;
        a plant that counts the commands and does not follow them fails the test.
        """
        started_s = max(n.started_s for n in self.nodes.values())
        truth_after = len(self.truth.values(started_s))
        angles_after = len(self.angles.values(started_s))
        received = self._frames_received(started_s)
        estimator = self.nodes.get('estimator')
        # The estimator alive and reporting after the restart, its count of frames received
        # unchanged since then, while the plant published.
        if (truth_after > 10 * TRACK_SAMPLES and angles_after == 0 and estimator is not None
                and estimator.alive and received is not None and received[0] == received[1]):
            pytest.xfail(f'{truth_after} true angles of the restarted plant, no estimated '
                         f'angle within {timeout_s:g} s, the estimator reporting '
                         f'{received[1]} frames received, as before the restart: the frames '
                         'did not reach it (Fast DDS shared memory after a SIGKILL, '
                         'eProsima/Fast-DDS#5469); ' + self.outputs())
        commanded = [v for v in self.commands.values(started_s) if v > 0.0]
        applied = self._count_since('plant', 'commands', started_s)
        plant = self.nodes.get('plant')
        if (len(commanded) > TRACK_SAMPLES and plant is not None and plant.alive
                and applied is not None and applied[0] == applied[1]):
            pytest.xfail(f'{len(commanded)} commands above 0 Pa after the restart reached the '
                         f'test, the plant counting {applied[1]} commands in {timeout_s:g} s, '
                         'as in its first report: they did not reach it (Fast DDS shared '
                         'memory after a SIGKILL, eProsima/Fast-DDS#5469); ' + self.outputs())

    def _counts(self, node: str, key: str):
        """[(arrival time, int value of `key`)] of the /diagnostics statuses of `node`."""
        prefix = f'{self.ns}/{node}: '
        return [(t, int(status[key])) for t, v in self.diagnostics
                for name, status in v.items() if name.startswith(prefix) and key in status]

    def _count_since(self, node: str, key: str, since_s: float):
        """(first, latest) `key` of `node` reported after since_s, the latest after + 5 s.

        None unless it reported both.
        """
        counts = self._counts(node, key)
        first = [c for t, c in counts if t > since_s]
        later = [c for t, c in counts if t > since_s + 5.0]
        return (first[0], later[-1]) if first and later else None

    def _frames_received(self, since_s: float):
        """(before, latest) 'frames received' of the estimator's /diagnostics about since_s.

        None unless it reported both before since_s and, later, after since_s + 5 s.
        """
        counts = self._counts('estimator', 'frames received')
        before = [c for t, c in counts if t < since_s]
        after = [c for t, c in counts if t > since_s + 5.0]
        return (before[-1], after[-1]) if before and after else None

    def status(self, node: str, since_s: float) -> dict:
        """Return the first /diagnostics status of `node` that arrived after since_s."""
        suffix = f'{self.ns}/{node}: '

        def find():
            return next((s for t, v in self.diagnostics if t > since_s
                         for name, s in v.items() if name.startswith(suffix)), None)
        assert self.probe.spin_until(find, 5.0), f'no diagnostics of {node}'
        return find()

    def set_parameters(self, node: str, **values) -> dict:
        return set_each(self.probe, f'{self.ns}/{node}', **values)

    def outputs(self) -> str:
        return '\n'.join(f'--- {n.name}:\n{n.output()[-2000:]}' for n in self.nodes.values())


def test_count_since_is_the_first_report_after_and_the_latest_5_s_later():
    loop = Loop.__new__(Loop)
    loop.ns = '/x'
    loop.diagnostics = [(t, {'/x/plant: state': {'commands': str(c)},
                             '/x/estimator: frames': {'frames received': str(10 * c)}})
                        for t, c in ((1.0, 40), (2.5, 0), (3.5, 0), (8.0, 0), (9.0, 7))]
    assert loop._count_since('plant', 'commands', 2.0) == (0, 7)
    assert loop._count_since('plant', 'commands', 4.0) is None     # nothing after 9 s
    assert loop._frames_received(2.0) == (400, 70)


def set_each(probe, node: str, **values) -> dict:
    """Each parameter set on its own through the node's service: name -> (ok, reason)."""
    client = AsyncParameterClient(probe.node, node)
    assert probe.spin_until(client.services_are_ready, 30.0), f'no parameters: {node}'
    results = {}
    for name, value in values.items():
        future = client.set_parameters([Parameter(name, value=value)])
        assert probe.spin_until(future.done, 20.0), f'set {name} on {node} timed out'
        result = future.result().results[0]
        results[name] = (result.successful, result.reason)
    return results


SIM_NODES = {'plant': ('plant_sim', 'plant', ()),
             'estimator': ('angle_estimator', 'estimator', ()),
             'controller': ('operator_controller', 'controller', ())}
#: The plant takes its commands through the probe's relay (actuator/pressure_relayed), which
#: the test can hold shut: a restarted plant whose frames flow before its command subscription
#: matches (a loaded machine can take most of a second), made deterministic.
RELAYED = 'actuator/pressure_relayed'
RELAY_NODES = {'plant': ('plant_sim', 'plant', ('-r', f'{topics.PRESSURE_CMD}:={RELAYED}')),
               'estimator': ('angle_estimator', 'estimator', ()),
               'controller': ('operator_controller', 'controller', ())}
#: How long the relay stays shut after the restarted plant's first frame [s].
LATE_MATCH_S = 1.0
BENCH_NODES = {'plant': ('plant_sim', 'plant',
                         ('-r', f'{topics.PRESSURE_CMD}:={topics.PRESSURE_OUT}')),
               'regulator': ('actuator_drivers', 'regulator', ()),
               'estimator': ('angle_estimator', 'estimator', ()),
               'controller': ('operator_controller', 'controller', ())}


@pytest.fixture(scope='module')
def probe():
    probe = Probe('safety_probe')
    try:
        yield probe
    finally:
        probe.close()


@contextlib.contextmanager
def _loop(probe, log_dir, ns, nodes):
    with probe.scope():
        loop = Loop(probe, log_dir, ns, nodes)
        try:
            yield loop
        finally:
            stop_all(loop.nodes.values())
    for node in loop.nodes.values():
        assert 'Traceback' not in node.output(), node.output()


@pytest.fixture(scope='module')
def sim(probe, tmp_path_factory):
    with _loop(probe, tmp_path_factory.mktemp('sim'), '/safety_sim', SIM_NODES) as loop:
        yield loop


@pytest.fixture(scope='module')
def relay(probe, tmp_path_factory):
    with _loop(probe, tmp_path_factory.mktemp('relay'), '/safety_relay', RELAY_NODES) as loop:
        out = probe.publisher(Float64, f'{loop.ns}/{RELAYED}', STATE_PUB_QOS)
        loop.relay_open = True

        def forward(msg):
            if loop.relay_open:
                out.publish(msg)
        sub = probe.node.create_subscription(Float64, f'{loop.ns}/{topics.PRESSURE_CMD}',
                                             forward, PROBE_QOS)
        try:
            yield loop
        finally:
            probe.node.destroy_subscription(sub)


@pytest.fixture(scope='module')
def bench(probe, tmp_path_factory):
    with _loop(probe, tmp_path_factory.mktemp('bench'), '/safety_bench', BENCH_NODES) as loop:
        yield loop


#: Run-time updates an operator could try on a limit-bearing parameter: node -> {name:
#: (value, refused?)}. The refused ones must say why; none may raise a command above the
#: start-up limit.
ATTEMPTS = {
    'controller': {'dead_zone_pa': (30e3, True), 'youngs_modulus_pa': (2.88e6, True),
                   'p_max_pa': (59e3, True), 'p_min_pa': (30e3, True),
                   'watchdog_timeout_s': (60.0, True), 'pressure_margin': (0.0, False)},
    'plant': {'safety_cap_pa': (60e3, True), 'regulator_min_pa': (30e3, True),
              'command_timeout_s': (60.0, True), 'regulator_max_pa': (1e6, False)},
}
#: What the accepted ones go back to.
RESTORE = {'controller': {'pressure_margin': 0.05}, 'plant': {'regulator_max_pa': 100e3}}


def test_no_run_time_update_lifts_a_pressure_limit(sim):
    sim.ensure_tracking()
    start_s = time.monotonic()
    report = []
    try:
        for node, attempts in ATTEMPTS.items():
            results = sim.set_parameters(node, **{k: v for k, (v, _) in attempts.items()})
            for name, (value, refused) in attempts.items():
                ok, reason = results[name]
                report.append(f'{node} {name}={value:g}: '
                              + ('accepted' if ok else f'refused ({reason})'))
                assert ok != refused, report[-1]
                if refused:
                    assert reason, report[-1]
        sim.probe.spin_for(3.0)     # the loop under whatever was accepted
    finally:
        for node, values in RESTORE.items():
            sim.set_parameters(node, **values)
    highest_cmd = max(sim.commands.values(start_s))
    highest_chamber = max(sim.chamber.values(start_s))
    print('run-time updates at 3.0 rad:\n  ' + '\n  '.join(report)
          + f'\n  highest command {highest_cmd:.1f} Pa, chamber {highest_chamber:.1f} Pa '
          f'(limit {NOMINAL_RATED_PRESSURE_PA:.1f} Pa)', file=sys.stderr)
    assert highest_cmd <= NOMINAL_RATED_PRESSURE_PA * (1 + 1e-12)
    assert highest_chamber <= NOMINAL_RATED_PRESSURE_PA * (1 + 1e-9)
    assert all(abs(v - REFERENCE_RAD) <= TRACK_BAND_RAD for v in sim.truth.values(start_s + 1.0))


def _restart_peak(loop, name, after_start=lambda: None):
    """Kill `name` with SIGKILL once the loop tracks, start it again; return the peak after.

    Waits until the loop has noticed (the plant: the controller's watchdog
    sends 0 Pa; the regulator: the plant's timeout empties the actuator);
    returns the peak true angle after the restart, when it restarted, and how long the
    machine stalled the loop while it went back to the reference (_retrack_stall_s).
    """
    loop.ensure_tracking()
    held_pa = loop.chamber.last()
    killed_s = loop.nodes[name].send(signal.SIGKILL)
    if name == 'plant':
        def noticed():
            return loop.commands[-1][0] > killed_s and loop.commands.last() == 0.0
    else:
        def noticed():
            return (loop.chamber[-1][0] > killed_s and loop.chamber.last() < 0.01 * held_pa
                    and abs(loop.truth.last()) < 0.05)
    assert loop.probe.spin_until(noticed, 20.0), (loop.commands.values()[-3:], loop.outputs())
    # As long again as it took to empty: the gap in which a controller would wind up.
    loop.probe.spin_for(1.0)
    restarted_s = loop.nodes[name].start().started_s
    after_start()
    loop.ensure_tracking()
    loop.probe.spin_for(2.0)      # past any overshoot
    return (max(loop.truth.values(restarted_s)), restarted_s,
            _retrack_stall_s(loop.truth, loop.commands, restarted_s))


def _retrack_stall_s(truth, commands, restarted_s):
    """How long the machine held the loop up while it went back to the reference [s].

    From the first true angle above 0.05 rad after the restart (the loop moving again; the
    restart's own gap is before it) to the peak: the longer stall_s of the true angles and
    the commands. A loaded machine that holds the loop in a transient makes it overshoot
    (the staircase over DDS: 5.5 % and 12.7 % on steps whose twins did not), wound up or
    not; stall_s counts gaps longer than 1.5 times the stream's median gap.
    """
    after = [(t, v) for t, v in truth if t > restarted_s]
    moving = next((t for t, v in after if v > 0.05), None)
    if moving is None:
        return 0.0
    peak_t = max(after, key=lambda sample: sample[1])[0]
    return max(stall_s([t for t, _ in samples], moving, peak_t)
               for samples in (truth, commands))


def test_retrack_stall_counts_the_gaps_from_the_loop_moving_to_the_peak():
    truth = [(0.1 * k, 0.0) for k in range(10)]                      # restart's gap after 0.9
    truth += [(2.0 + 0.1 * k, min(0.2 * k, 3.1)) for k in range(30)]  # peak at 3.6
    commands = [(t, 1.0) for t, _ in truth]
    assert _retrack_stall_s(truth, commands, 0.5) == 0.0
    late = [(t + 0.3 * (t > 2.75), v) for t, v in commands]             # held 0.3 s at 2.75
    assert _retrack_stall_s(truth, late, 0.5) == pytest.approx(0.3)
    assert _retrack_stall_s([(1.0, 0.0)], [], 0.5) == 0.0


#: The peak allowed where the machine held the loop up on its way back: a stall alone made
#: steps overshoot up to 12.7 % (the staircase over DDS) and 10.3 % here (3.31 rad), a wound-up
#: controller peaked at 3.547-3.605 rad (18-20 %, docs/safety.md); 15 % tells them apart.
STALLED_PEAK_FRACTION = 1.15


def _judge_peak(peak, stalled_s, details):
    """Hold the 5 % peak on a run the machine did not stall, 15 % on a stalled one."""
    fraction = STALLED_PEAK_FRACTION if stalled_s > 0.0 else PEAK_FRACTION
    if stalled_s > 0.0:
        print(f'stalled {stalled_s:.3f} s on the way back: peak {peak:.4f} rad judged against '
              f'{fraction:g} x the reference', file=sys.stderr)
    assert peak <= fraction * REFERENCE_RAD, details()


def _trace(loop, since_s):
    """For a failure: commands and true angles after since_s, times relative to it."""
    return {'commands': [(round(t - since_s, 3), round(v)) for t, v in loop.commands
                         if t > since_s][:60],
            'truth': [(round(t - since_s, 3), round(v, 3)) for t, v in loop.truth
                      if t > since_s][:60]}


def test_a_restarted_plant_does_not_wind_up_the_controller(relay):
    """Its frames reach the estimator LATE_MATCH_S before its commands reach it."""
    def late_match():
        relay.relay_open = False
        first = relay.probe.spin_until(lambda: relay.truth.first_time(
            lambda _a: True, relay.nodes['plant'].started_s), 30.0)
        assert first, relay.outputs()
        relay.probe.spin_until(lambda: time.monotonic() > first + LATE_MATCH_S, 5.0)
        relay.relay_open = True
    try:
        peak, restarted_s, stalled_s = _restart_peak(relay, 'plant', late_match)
    finally:
        relay.relay_open = True
    status = relay.status('controller', time.monotonic())
    print(f'plant SIGKILL and restart at {REFERENCE_RAD} rad, its commands {LATE_MATCH_S:g} s '
          f'after its frames: peak angle {peak:.4f} rad; controller: '
          f'{status.get("commands_lost_events")} freezes', file=sys.stderr)
    # What tells a transport that lost the restarted plant's frames (ensure_tracking) sees
    # them arrive when it does not.
    assert relay.probe.spin_until(lambda: relay._frames_received(restarted_s), 15.0)
    before, latest = relay._frames_received(restarted_s)
    assert latest > before, (before, latest)
    _judge_peak(peak, stalled_s, lambda: (peak, _trace(relay, restarted_s),
                                          relay.nodes['controller'].output()[-3000:]))


def test_a_restarted_regulator_driver_does_not_wind_up_the_controller(bench):
    peak, restarted_s, stalled_s = _restart_peak(bench, 'regulator')
    status = bench.status('controller', time.monotonic())
    print(f'regulator SIGKILL and restart at {REFERENCE_RAD} rad: peak angle {peak:.4f} rad; '
          f'controller: {status.get("commands_lost_events")} freezes', file=sys.stderr)
    _judge_peak(peak, stalled_s, lambda: (peak, _trace(bench, restarted_s),
                                          bench.nodes['controller'].output()[-3000:]))


def test_the_estimators_warn_period_changed_while_frames_are_rejected_does_not_kill_it(
        probe, tmp_path):
    """The log throttle of rclpy raises when a call site's period changes; ours does not."""
    ns = '/safety_est'
    with probe.scope():
        rejected = probe.record(UInt64, f'{ns}/angle_estimator/rejected_frames')
        frames = probe.publisher(Image, f'{ns}/{topics.IMAGE}', IMAGE_PUB_QOS)
        bad = Image(height=16, width=16, encoding='rgb16', step=96, data=bytes(16 * 96))
        probe.timer(0.05, lambda: frames.publish(bad))
        estimator = NodeProcess('safety_estimator', node_argv(
            'angle_estimator', 'estimator', '-r', f'__ns:={ns}'), tmp_path).start()
        try:
            assert probe.spin_until(lambda: rejected.last(0) > 0, 30.0), estimator.output()
            changes = []
            for period_s in (5.0, 1.0, 0.2, 5.0, 1.0):
                since = rejected.last(0)
                results = set_each(probe, f'{ns}/estimator', warn_period_s=period_s)
                assert results['warn_period_s'][0], results
                # Still alive and still rejecting (and warning) after the change.
                assert probe.spin_until(lambda: rejected.last(0) >= since + 5
                                        or not estimator.alive, 10.0)
                assert estimator.alive, estimator.output()
                changes.append(period_s)
        finally:
            stop_all([estimator])
    output = estimator.output()
    print(f'estimator warn_period_s changed to {changes} while rejecting: alive, '
          f'{int(rejected.last(0))} frames rejected, '
          f'{output.count("frame rejected")} warnings', file=sys.stderr)
    assert 'Traceback' not in output and 'ValueError' not in output, output
    assert estimator.process.returncode == 0


#: Every node of a graph, on simulation time; the controller's commands are what the test
#: watches for the 0 Pa.
STOP_NODES = {'plant': ('plant_sim', 'plant', ('-p', 'use_sim_time:=true')),
              'estimator': ('angle_estimator', 'estimator', ('-p', 'use_sim_time:=true')),
              'controller': ('operator_controller', 'controller', ('-p', 'use_sim_time:=true')),
              'regulator': ('actuator_drivers', 'regulator', ('-p', 'use_sim_time:=true'))}
STOP_WITHIN_S = 1.0
#: A bare node on the workspace's run_node (no work of its own at the stop): signalled with the
#: graph, its exit time is what the machine adds to any node's stop in this run.
BARE_NODE = ('import sys\n'
             'import rclpy.node\n'
             'from actuator_ros_utils.node_main import run_node\n'
             'class Bare(rclpy.node.Node):\n'
             '    def __init__(self):\n'
             '        super().__init__("stop_reference")\n'
             '        print("ready", flush=True)\n'
             '    def on_shutdown(self):\n'
             '        pass\n'
             'sys.exit(run_node(Bare, "stop_reference", "a bare node", (), sys.argv))\n')


class ForeignTraffic:
    """Send what other graphs in the domain send, at their rates.

    Their /clock (other times, jumping back and forth), frames, angles and commands on the
    root namespace's topics.
    """

    def __init__(self, probe):
        self.clock = probe.publisher(Clock, topics.CLOCK, CLOCK_PUB_QOS)
        self.frames = probe.publisher(Image, topics.IMAGE, IMAGE_PUB_QOS)
        self.angles = probe.publisher(Float64, topics.ANGLE, STATE_PUB_QOS)
        self.commands = probe.publisher(Float64, topics.PRESSURE_CMD, STATE_PUB_QOS)
        self.frame = Image(height=480, width=640, encoding='rgb8', step=1920,
                           data=bytes(480 * 1920))
        self.k = 0
        probe.timer(0.01, self.tick)

    def tick(self):
        self.k += 1
        sec = 1_000 + (self.k % 7) * 100 if self.k % 2 else 5   # jumps back and forth
        self.clock.publish(Clock(clock=Time(sec=sec)))
        self.angles.publish(Float64(data=1.0))
        self.commands.publish(Float64(data=5000.0))
        if self.k % 10 == 0:
            self.frames.publish(self.frame)


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM], ids=['SIGINT', 'SIGTERM'])
def test_every_node_stops_within_1_s_under_a_clock_and_foreign_traffic(probe, tmp_path, sig):
    """Stop a graph on the probe's /clock (100 Hz) amid another graph's traffic.

    The graph runs in a namespace while another graph's traffic (its /clock
    too) fills the domain; the signal goes to every node at once.
    Each exits within STOP_WITHIN_S plus what a bare node signalled with them took to
    exit in the same run (a loaded machine delays every interpreter's stop alike; a node
    that waited for its simulated clock or the traffic would not be within it).
    """
    ns = '/safety_stop'
    with probe.scope():
        clock = probe.publisher(Clock, f'{ns}/clock', CLOCK_PUB_QOS)
        sim_ns = {'t': 1_000_000_000}

        def tick():
            sim_ns['t'] += 10_000_000
            clock.publish(Clock(clock=Time(sec=sim_ns['t'] // 10**9,
                                           nanosec=sim_ns['t'] % 10**9)))
        probe.timer(0.01, tick)
        ForeignTraffic(probe)
        loop = Loop(probe, tmp_path, ns, {
            name: (pkg, exe, (*extra, '-r', f'/clock:={ns}/clock'))
            for name, (pkg, exe, extra) in STOP_NODES.items()})
        # The verdict on the 0 Pa is this reliable reader's (loop.commands is best effort).
        commands = probe.record(Float64, f'{ns}/{topics.PRESSURE_CMD}', qos=RELIABLE_PROBE_QOS)
        bare = NodeProcess('stop_reference', [sys.executable, '-c', BARE_NODE, '--ros-args',
                                              '-r', f'__ns:={ns}'], tmp_path).start()
        try:
            loop.ensure_tracking()
            assert probe.spin_until(lambda: 'ready' in bare.output() or not bare.alive,
                                    30.0) and bare.alive, bare.output()
            signalled = {**loop.nodes, 'reference': bare}
            sent = {name: node.send(sig) for name, node in signalled.items()}
            stopped = {}

            def all_stopped():
                for n, node in signalled.items():
                    if n not in stopped and not node.alive:
                        stopped[n] = time.monotonic()
                return len(stopped) == len(signalled)
            probe.spin_until(all_stopped, 10.0)
            probe.spin_for(0.2)
        finally:
            stop_all([*loop.nodes.values(), bare])
    reference_s = stopped.get('reference', math.inf) - sent['reference']
    times = {n: stopped.get(n, math.inf) - sent[n] for n in loop.nodes}
    zero_s = commands.first_time(lambda p: p == 0.0, sent['controller'])
    print(f'{signal.Signals(sig).name} on sim time with foreign traffic: exits '
          + ', '.join(f'{n} {t:.3f} s' for n, t in times.items())
          + f' (a bare node {reference_s:.3f} s)'
          + (f'; the controller\'s 0 Pa {zero_s - sent["controller"]:.3f} s after the signal'
             if zero_s else '; no 0 Pa'), file=sys.stderr)
    codes = {n: node.process.returncode for n, node in loop.nodes.items()}
    assert reference_s < math.inf and bare.process.returncode == 0, bare.output()
    assert all(t <= STOP_WITHIN_S + reference_s for t in times.values()), \
        (times, reference_s, loop.outputs())
    assert codes == {n: 0 for n in codes}, (codes, loop.outputs())
    assert zero_s is not None and commands.values(sent['controller'])[-1] == 0.0


def _dump_and_load(loop, node: str):
    """Do `ros2 param dump` then `ros2 param load` through the parameter services.

    Get every parameter, set every one back; return the names refused and whether each
    refused one is read-only.
    """
    client = AsyncParameterClient(loop.probe.node, f'{loop.ns}/{node}')
    assert loop.probe.spin_until(client.services_are_ready, 30.0), f'no parameters: {node}'

    def call(future):
        assert loop.probe.spin_until(future.done, 20.0), f'{node}: a parameter call timed out'
        return future.result()
    names = list(call(client.list_parameters([], 0)).result.names)
    values = call(client.get_parameters(names)).values
    dump = {n: parameter_value_to_python(v) for n, v in zip(names, values)}
    results = call(client.set_parameters([Parameter(n, value=v) for n, v in dump.items()]))
    refused = [n for n, r in zip(dump, results.results) if not r.successful]
    described = call(client.describe_parameters(refused)).descriptors
    read_only = {d.name: d.read_only for d in described}
    return dump, refused, read_only


def test_loading_the_parameter_dump_of_every_node_changes_nothing(sim):
    sim.ensure_tracking()
    before = sim.status('controller', time.monotonic())
    start_s = time.monotonic()
    report = []
    for node in ('plant', 'estimator', 'controller'):
        dump, refused, read_only = _dump_and_load(sim, node)
        report.append(f'{node}: {len(dump)} set back, refused (read-only) {refused}')
        assert all(read_only.get(n) for n in refused), (node, refused, read_only)
        if node == 'controller':
            # The parameter says what the loop tracks (the topic's reference).
            assert dump['reference'] == REFERENCE_RAD, dump['reference']
    sim.probe.spin_for(3.0)
    after = sim.status('controller', time.monotonic())
    truth = sim.truth.values(start_s)
    commands = sim.commands.values(start_s)
    print('dump and load at 3.0 rad: ' + '; '.join(report) + f'; then the angle in '
          f'[{min(truth):.4f}, {max(truth):.4f}] rad, commands in [{min(commands):.0f}, '
          f'{max(commands):.0f}] Pa; integral {before.get("integral_pa")} -> '
          f'{after.get("integral_pa")} Pa', file=sys.stderr)
    assert all(abs(v - REFERENCE_RAD) <= TRACK_BAND_RAD for v in truth)
    assert min(commands) > 0.5 * max(commands)            # no 0 Pa, no new start
    # Not frozen meanwhile: its commands were applied all along (no false alarm; a freeze at
    # start-up, before the plant's subscription matched, is a true one).
    assert after['commands_applied'] == 'true', after
    assert after['commands_lost_events'] == before['commands_lost_events'], (before, after)


def test_diagnostics_name_their_hardware_and_string_choices_are_constraints(sim):
    """Check each node's /diagnostics hardware_id and its string parameters' choices.

    A string parameter's choices are in its descriptor's
    additional_constraints (what `ros2 param describe` shows).
    """
    sim.ensure_tracking()
    since = time.monotonic()
    ids = {node: None for node in ('plant', 'estimator', 'controller')}

    def all_seen():
        return all(v is not None for v in ids.values())
    sub = sim.probe.node.create_subscription(
        DiagnosticArray, topics.DIAGNOSTICS, lambda msg: [
            ids.__setitem__(s.name.split(': ')[0].rsplit('/', 1)[1], s.hardware_id)
            for s in msg.status if s.name.startswith(f'{sim.ns}/')
            and s.name.split(': ')[0].rsplit('/', 1)[1] in ids], PROBE_QOS)
    try:
        assert sim.probe.spin_until(all_seen, 10.0), ids
    finally:
        sim.probe.node.destroy_subscription(sub)
    client = AsyncParameterClient(sim.probe.node, f'{sim.ns}/controller')
    assert sim.probe.spin_until(client.services_are_ready, 30.0)
    future = client.describe_parameters(['mode', 'design_model'])
    assert sim.probe.spin_until(future.done, 20.0)
    constraints = {d.name: d.additional_constraints for d in future.result().descriptors}
    print(f'hardware_id: {ids}; constraints: {constraints} ({time.monotonic() - since:.1f} s)',
          file=sys.stderr)
    assert all(ids.values()), ids
    from operator_controller.parameters import MODES
    assert constraints['mode'] == 'one of: ' + ', '.join(MODES), constraints
    assert constraints['design_model'].startswith('one of: bellows'), constraints


@pytest.mark.parametrize('compressed', [False, True])
def test_the_compressed_topic_is_advertised_only_when_enabled(probe, tmp_path, compressed):
    ns = f'/safety_cmp_{str(compressed).lower()}'
    plant = NodeProcess(f'plant_{compressed}', node_argv(
        'plant_sim', 'plant', '-r', f'__ns:={ns}', '-p', f'compressed:={str(compressed).lower()}'),
        tmp_path).start()
    node = probe.node
    try:
        # Discovery: the raw topic of the same node is seen first (or with it).
        assert probe.spin_until(lambda: node.get_publishers_info_by_topic(
            f'{ns}/{topics.IMAGE}'), 30.0), plant.output()
        probe.spin_until(lambda: node.get_publishers_info_by_topic(
            f'{ns}/{topics.IMAGE_COMPRESSED}'), 3.0)
        advertised = bool(node.get_publishers_info_by_topic(f'{ns}/{topics.IMAGE_COMPRESSED}'))
    finally:
        stop_all([plant])
    print(f'compressed:={compressed}: camera/image_raw/compressed advertised {advertised}',
          file=sys.stderr)
    assert advertised == compressed


def _signal_a_blocked_node(probe, tmp_path, sig, name, extra=()):
    """Start tests/blocking_node.py, block its main thread in C, signal it.

    Returns (node, commands, sent_s, exit_s, zero_s): zero_s is when its 0 Pa arrived
    (waited for, within 2 s of the exit), or None.
    """
    ns = f'/safety_{name}'
    node = NodeProcess(name, [sys.executable, str(HERE / 'blocking_node.py'), *extra,
                              '--ros-args', '-r', f'__ns:={ns}'], tmp_path)
    with probe.scope():
        commands = probe.record(Float64, f'{ns}/{topics.PRESSURE_CMD}')
        block = probe.publisher(Empty, f'{ns}/block', 10)
        node.start()
        try:
            assert probe.spin_until(lambda: len(commands) >= 5 and block.get_subscription_count()
                                    or not node.alive, 30.0), node.output()
            # Blocked: no command for a while (the timer cannot run either). The block is
            # sent until then (seen beside two CPU-bound processes: one block was lost).
            def blocked():
                return commands[-1][0] < time.monotonic() - 0.5
            send_until(lambda: block.publish(Empty()), blocked, probe.spin_until, 15.0)
            assert blocked(), node.output()
            sent_s = node.send(sig)
            assert probe.spin_until(lambda: not node.alive, 10.0)
            exit_s = time.monotonic() - sent_s
            probe.spin_until(lambda: commands.first_time(lambda p: p == 0.0, sent_s), 2.0)
        finally:
            stop_all([node])
    return node, commands, sent_s, exit_s, commands.first_time(lambda p: p == 0.0, sent_s)


def test_a_stop_whose_safe_value_blocks_in_the_middleware_still_ends_in_time(probe, tmp_path):
    """Main thread blocked in C, and on_shutdown blocked as well (a publish stuck in rmw).

    The signal thread's stand-in gives up after STOP_STAND_IN_S, says so, and the process
    ends within STOP_WITHIN_S: the pressure's applier then times out to 0 Pa.
    """
    node, _, _, exit_s, zero_s = _signal_a_blocked_node(
        probe, tmp_path, signal.SIGTERM, 'blocked_stop', ('--stop-blocks',))
    output = node.output()
    print(f'SIGTERM, on_shutdown blocked: exit {node.process.returncode} {exit_s:.3f} s after '
          'the signal', file=sys.stderr)
    assert exit_s <= STOP_WITHIN_S, output
    assert node.process.returncode == 1, output
    assert (f'on_shutdown had not returned {stop_signals.STOP_STAND_IN_S:g} s into the stop'
            in output), output
    assert zero_s is None   # it never got out


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM], ids=['SIGINT', 'SIGTERM'])
def test_a_node_whose_main_thread_is_blocked_in_c_code_still_stops_with_0_pa(probe, tmp_path,
                                                                             sig):
    """Stop a node whose main thread waits in C: the signal thread does it.

    The Python signal handler cannot run while the main thread waits in C
    (here a callback that waits 30 s in rcl_wait).
    """
    node, commands, sent_s, exit_s, zero_s = _signal_a_blocked_node(
        probe, tmp_path, sig, f'blocked_{signal.Signals(sig).name.lower()}')
    output = node.output()
    print(f'{signal.Signals(sig).name} to a node blocked in C: exit {node.process.returncode} '
          f'{exit_s:.3f} s after the signal, 0 Pa '
          + (f'{zero_s - sent_s:.3f} s' if zero_s else 'never'), file=sys.stderr)
    assert exit_s <= STOP_WITHIN_S, output
    assert 'safe stop from the signal thread' in output, output
    if zero_s is None and 'on_shutdown had not returned' in output:
        # The publish of 0 Pa itself blocked inside the middleware (ros2/rmw#209; seen once
        # beside two CPU hogs): the node still ended in time, and the plant's command
        # timeout (tested in test_plant_node) is what takes the pressure to 0 Pa then.
        assert node.process.returncode == 1, output
        pytest.xfail(f'the 0 Pa publish blocked in the middleware; exit {exit_s:.3f} s')
    # Exit 0: the stand-in's safe stop completed (1 only when on_shutdown did not return).
    assert node.process.returncode == 0, output
    assert zero_s is not None and commands.last() == 0.0, output
