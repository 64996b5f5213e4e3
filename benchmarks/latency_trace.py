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

"""Instrumented camera frame -> pressure command run: where the time goes, stage by stage.

    python benchmarks/latency_trace.py [--rate HZ ...] [--duration S] [--json OUT]

Runs the real plant, estimator and controller executables' `main()` (the
same code, parameters and Fast DDS profile as bench_latency) with timing
hooks wrapped around their functions, plus a probe that receives the
commands; each process writes its event times (CLOCK_REALTIME, comparable
across processes and with the frame stamps) when it stops. Then each frame
is followed from its stamp to the command that answers it:

    plant      stamp (capture) -> rendered -> bytes made -> publish() returned
    estimator  rcl_wait returned -> take -> callback -> decode -> estimate
               -> actuator/angle published
    controller rcl_wait returned -> take -> callback -> command publish()
    probe      command callback

Hooks: rclpy's WaitSet.wait and Executor._take_subscription (where the
executor uses them), Publisher.publish, and the nodes' own methods. An
executor that does not go through these (rclpy's C++ EventsExecutor) leaves
the wait/take stages merged into the next one. The hooks cost a few
microseconds per event; the collector is off in hooked processes (the
recorded events would make it run for milliseconds; the nodes without hooks
collect next to nothing). Not a benchmark of its own: bench_latency.py has
the figures without hooks; this tells which stage to work on. Also printed:
each process's CPU time per frame (all its threads) and, where the wait set
is visible, how often rcl_wait returned per frame.

    --executor events|single          ACTUATOR_ROS_EXECUTOR for every process
    LATENCY_TRACE_PROFILE=DIR         cProfile (this thread's CPU time) of each node
    LATENCY_TRACE_GC_ONLY=1           no hooks, only the garbage collections
"""

import argparse
import atexit
import bisect
import gc
import json
import os
import pathlib
import shutil
import sys
import tempfile
import time

HERE = pathlib.Path(__file__).resolve()
sys.path.insert(0, str(HERE.parent))

_now = time.time_ns  # CLOCK_REALTIME: the node clocks (and so the frame stamps) use it
EVENTS = {}


def _record(kind, *values):
    EVENTS.setdefault(kind, []).append(values)


def _wrap(owner, name, kind, with_args=None):
    """Replace owner.name by a wrapper recording (start, end[, with_args(args)])."""
    original = getattr(owner, name)

    def wrapper(*args, **kwargs):
        start = _now()
        try:
            return original(*args, **kwargs)
        finally:
            extra = () if with_args is None else with_args(args)
            _record(kind, start, _now(), *extra)
    setattr(owner, name, wrapper)
    return original


def _cpu(_args):
    """Return this process's CPU time so far [ns] (all threads), recorded with a callback."""
    return (time.process_time_ns(),)


# -- hooks (installed in the traced process before the node starts) ----------------------
def _hook_rclpy():
    import rclpy.executors as executors
    import rclpy.publisher as publisher
    real = executors._rclpy

    class TracedWaitSet(real.WaitSet):
        def wait(self, timeout_nsec):
            try:
                return super().wait(timeout_nsec)
            finally:
                _record('wait', _now())

    class Proxy:
        WaitSet = TracedWaitSet

        def __getattr__(self, name):
            return getattr(real, name)
    executors._rclpy = Proxy()
    _wrap(executors.Executor, '_take_subscription', 'take', lambda args: (args[1].topic,))
    _wrap(publisher.Publisher, 'publish', 'publish', lambda args: (args[0].topic,))


def _hook_plant():
    from actuator_ros_utils.image_cdr import ImageCdrWriter
    from plant_sim import plant_node
    from plant_sim.camera import CameraRenderer
    from plant_sim.dynamics import PlantSimulator
    _wrap(plant_node.PlantNode, '_render', 'render', lambda args: (int(args[1]),))
    _wrap(plant_node.PlantNode, '_on_tick', 'tick', _cpu)
    _wrap(PlantSimulator, 'advance', 'advance')
    _wrap(CameraRenderer, 'render_into', 'render_into')
    _wrap(ImageCdrWriter, 'to_bytes', 'to_bytes')
    return plant_node.main


def _hook_estimator():
    from angle_estimator import estimator_node, frame_stream
    from angle_estimator.estimator import AngleEstimator
    _wrap(estimator_node.EstimatorNode, '_on_raw', 'callback', _cpu)
    decode = frame_stream.decode_image

    def traced_decode(buffer):
        start = _now()
        msg = decode(buffer)
        _record('decode', start, _now(), msg.stamp.nanoseconds)
        return msg
    frame_stream.decode_image = traced_decode
    estimate_view = AngleEstimator.estimate_view

    def traced_estimate(self, *args, **kwargs):
        start, cpu = _now(), time.thread_time_ns()
        try:
            return estimate_view(self, *args, **kwargs)
        finally:
            _record('estimate', start, _now(), time.thread_time_ns() - cpu)
    AngleEstimator.estimate_view = traced_estimate
    return estimator_node.main


def _hook_controller():
    from operator_controller import controller_node
    _wrap(controller_node.ControllerNode, '_on_angle', 'callback', _cpu)
    return controller_node.main


HOOKS = {'plant': _hook_plant, 'estimator': _hook_estimator, 'controller': _hook_controller}


def _dump(path):
    pathlib.Path(path).write_text(json.dumps(EVENTS))


def _hook_gc():
    started = {}

    def callback(phase, info):
        if phase == 'start':
            started['t'] = _now()
        else:
            _record('gc', started.get('t', 0), _now(), info['generation'])
    gc.callbacks.append(callback)


def traced_main(node, out, argv):
    _hook_gc()
    if os.environ.get('LATENCY_TRACE_GC_ONLY'):  # the collections alone, nothing else recorded
        main = {'plant': 'plant_sim.plant_node', 'estimator': 'angle_estimator.estimator_node',
                'controller': 'operator_controller.controller_node'}[node]
        main = __import__(main, fromlist=['main']).main
    else:
        _hook_rclpy()
        main = HOOKS[node]()
        # The recorded events would otherwise make the collector run for milliseconds
        # (the nodes without hooks collect next to nothing: LATENCY_TRACE_GC_ONLY=1 shows it).
        gc.disable()
    atexit.register(_dump, out)
    sys.argv = [node, *argv]
    profiles = os.environ.get('LATENCY_TRACE_PROFILE')  # a directory: cProfile <node>.prof there
    if profiles:
        import cProfile
        profile = cProfile.Profile(time.thread_time_ns, 1e-9)  # CPU time of this thread
        atexit.register(profile.dump_stats, str(pathlib.Path(profiles) / f'{node}.prof'))
        return profile.runcall(main)
    return main()


# -- the run ------------------------------------------------------------------------------
def run_traced(rate_hz, duration_s=10.0, env=None):
    """Run the traced graph at a camera rate; the events of each process (dict by role).

    The probe is bench_latency's (run_node's loop, like the nodes).
    """
    import bench_latency
    from actuator_bringup.processes import ManagedProcess, stop_all
    tmp = pathlib.Path(tempfile.mkdtemp(prefix='latency_trace_'))
    env = env or bench_latency.latency_env()
    procs = []
    try:
        probe = ManagedProcess('probe', bench_latency._role(
            'probe', tmp / 'probe.json', tmp / 'probe.ready', bench_latency.REFERENCE_RAD),
            env, tmp / 'probe.log')
        procs.append(probe)
        for role, argv in bench_latency.graph_commands(rate_hz, tmp).items():
            procs.append(ManagedProcess(role, [sys.executable, str(HERE), '--node', role,
                                               '--out', tmp / f'{role}.json', '--', *argv[1:]],
                                        env, tmp / f'{role}.log'))
        bench_latency._wait_for(tmp, 'probe.ready', probe, timeout_s=60.0)
        time.sleep(bench_latency.WARMUP_S + duration_s)
        commands = bench_latency._collect(probe, tmp / 'probe.json')['commands_ns']
    finally:
        stop_all(procs)
    events = {'probe': {'command': [[t] for t in commands]}}
    for role in ('plant', 'estimator', 'controller'):
        path = tmp / f'{role}.json'
        if not path.exists():
            raise RuntimeError(f'{role} wrote no trace: '
                               + (tmp / f'{role}.log').read_text(errors='replace')[-800:])
        events[role] = json.loads(path.read_text())
    shutil.rmtree(tmp, ignore_errors=True)
    return events


def _column(events, kind, index=0, topic=None):
    rows = events.get(kind, [])
    if topic is not None:
        rows = [r for r in rows if r[-1] == topic]
    return sorted(r[index] for r in rows), rows


def _before(times, t):
    """Latest time <= t (None if none)."""
    i = bisect.bisect_right(times, t)
    return times[i - 1] if i else None


def _after(times, t):
    i = bisect.bisect_left(times, t)
    return times[i] if i < len(times) else None


STAGES = [
    ('plant: stamp -> frame rendered', 'P0', 'P1'),
    ('plant:   of which physics catch-up (stamp -> advance done)', 'P0', 'P0a'),
    ('plant:   of which render_into', 'P0b', 'P0c'),
    ('plant: rendered -> frame bytes made (stamp, to_bytes copy)', 'P1', 'P1b'),
    ('plant: rendered -> image publish() starts', 'P1', 'P2'),
    ('plant: image publish()', 'P2', 'P3'),
    ('image delivery: publish() returned -> estimator rcl_wait returned', 'P3', 'E0'),
    ('estimator wake-up: rcl_wait returned -> take starts', 'E0', 'E1'),
    ('estimator take (serialized bytes)', 'E1', 'E2'),
    ('estimator: take -> callback', 'E2', 'E3'),
    ('image delivery + wake-up + take (when not split)', 'P3', 'E3'),
    ('estimator: decode (CDR view)', 'E3', 'E4'),
    ('estimator: estimate', 'E4', 'E5'),
    ('estimator:   of which CPU time of its thread', 'E5c', None),
    ('estimator: estimate -> angle publish() returned', 'E5', 'E7'),
    ('angle hop: publish() start -> controller rcl_wait returned', 'E6', 'C0'),
    ('angle hop + controller wake-up + take (merged)', 'E6', 'C3'),
    ('controller wake-up: rcl_wait returned -> take starts', 'C0', 'C1'),
    ('controller take (Float64)', 'C1', 'C2'),
    ('controller: take -> callback', 'C2', 'C3'),
    ('controller: callback -> command publish()', 'C3', 'C5'),
    ('controller: command publish()', 'C5', 'C6'),
    ('command hop: publish() start -> probe callback', 'C5', 'R'),
    ('total: frame stamp -> command at the probe', 'P0', 'R'),
]


def follow_frames(events, skip_s=2.0):
    """One dict of event times [ns] per frame (keys of STAGES), frames after skip_s."""
    plant, est, ctrl, probe = (events[r] for r in ('plant', 'estimator', 'controller', 'probe'))
    to_bytes_end, _ = _column(plant, 'to_bytes', 1)
    image_pubs = sorted(tuple(r[:2]) for r in plant.get('publish', [])
                        if r[2] == 'camera/image_raw')
    renders = {r[2]: r[1] for r in plant.get('render', [])}
    render_starts = {r[2]: r[0] for r in plant.get('render', [])}
    advance_end, _ = _column(plant, 'advance', 1)
    render_into = sorted(tuple(r[:2]) for r in plant.get('render_into', []))
    est_wait, _ = _column(est, 'wait')
    est_take = sorted(tuple(r[:2]) for r in est.get('take', []) if r[2] == 'camera/image_raw')
    est_cb, _ = _column(est, 'callback')
    est_estimate = sorted(tuple(r[:2]) for r in est.get('estimate', []))
    est_cpu = {r[0]: r[2] for r in est.get('estimate', []) if len(r) > 2}
    angle_pubs = sorted(tuple(r[:2]) for r in est.get('publish', []) if r[2] == 'actuator/angle')
    ctrl_wait, _ = _column(ctrl, 'wait')
    ctrl_take = sorted(tuple(r[:2]) for r in ctrl.get('take', []) if r[2] == 'actuator/angle')
    ctrl_cb, _ = _column(ctrl, 'callback')
    cmd_pubs = sorted(tuple(r[:2]) for r in ctrl.get('publish', [])
                      if r[2] == 'actuator/pressure_cmd')
    commands, _ = _column(probe, 'command')
    first = None
    frames = []
    for start, end, stamp in sorted(est.get('decode', []), key=lambda r: r[0]):
        first = first or stamp
        if stamp - first < skip_s * 1e9 or stamp not in renders:
            continue
        f = {'P0': stamp, 'P1': renders[stamp], 'E4': end,
             'P0a': _before(advance_end, render_starts[stamp])}
        drawn = _first_pair_after(render_into, render_starts[stamp])
        if drawn:
            f['P0b'], f['P0c'] = drawn
        pub = _first_pair_after(image_pubs, renders[stamp])
        if pub is None:
            continue
        f['P3'] = pub[1]
        f['P2'] = pub[0]
        f['P1b'] = _before(to_bytes_end, pub[0])
        f['E3'] = _before(est_cb, start)
        take = _last_pair_before(est_take, f['E3'])
        if take is not None and take[0] >= f['P3'] - 5e6:
            f['E1'], f['E2'] = take
            f['E0'] = _before(est_wait, take[0])
        est_pair = _first_pair_after(est_estimate, end)
        angle = est_pair and _first_pair_after(angle_pubs, est_pair[1])
        if angle is None:
            continue
        f['E5'], (f['E6'], f['E7']) = est_pair[1], angle
        f['E5c'] = est_cpu.get(est_pair[0])
        take = _first_pair_after(ctrl_take, angle[0])
        cb = _after(ctrl_cb, take[1] if take else angle[0])
        if cb is None:
            continue
        if take is not None:
            f['C1'], f['C2'] = take
            f['C0'] = _before(ctrl_wait, take[0])
        f['C3'] = cb
        cmd = _first_pair_after(cmd_pubs, cb)
        if cmd is None:
            continue
        f['C5'], f['C6'] = cmd
        f['R'] = _after(commands, cmd[0])
        if f['R'] is not None:
            frames.append(f)
    return frames


def _first_pair_after(pairs, t):
    i = bisect.bisect_left(pairs, (t,))
    return pairs[i] if i < len(pairs) else None


def _last_pair_before(pairs, t):
    i = bisect.bisect_right(pairs, (t, float('inf')))
    return pairs[i - 1] if i else None


def stage_table(frames):
    """{stage: (median ms, p90 ms, frames)} over the frames that have both ends."""
    import numpy as np
    table = {}
    for name, a, b in STAGES:
        if b is None:  # a duration of its own
            values = [f[a] * 1e-6 for f in frames if f.get(a)]
        else:
            values = [(f[b] - f[a]) * 1e-6 for f in frames if f.get(a) and f.get(b)]
        if values:
            table[name] = (float(np.median(values)), float(np.percentile(values, 90)),
                           len(values))
    return table


def cpu_per_frame_us(events, frames):
    """CPU time per frame [us] of each process (all its threads) over the followed frames."""
    out = {}
    if not frames:
        return out
    first, last = frames[0]['P0'], frames[-1]['P0']
    for role, kind in (('plant', 'tick'), ('estimator', 'callback'), ('controller', 'callback')):
        calls = [r for r in events[role].get(kind, []) if first <= r[0] <= last + 50e6]
        if len(calls) > 1:
            out[f'{role} CPU per frame'] = (calls[-1][2] - calls[0][2]) / 1e3 / (len(calls) - 1)
    for role, kind in (('estimator', 'callback'), ('controller', 'callback')):
        waits = [t for t in _column(events[role], 'wait')[0] if first <= t <= last]
        calls = [r for r in events[role].get(kind, []) if first <= r[0] <= last]
        if waits and calls:
            out[f'{role} rcl_wait returns per frame'] = len(waits) / len(calls)
    return out


def print_table(rate_hz, table, cpu, load):
    print(f'\n== camera {rate_hz:g} Hz, load average {load:.2f}: median [p90] ms')
    for name, (median, p90, n) in table.items():
        print(f'  {name:<68s} {median:7.3f} [{p90:6.3f}]  n={n}')
    for key, value in cpu.items():
        unit = '' if 'returns' in key else ' us'
        print(f'  {key:<68s} {value:7.1f}{unit}')


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--rate', type=float, nargs='*', default=[10.0, 100.0])
    parser.add_argument('--duration', type=float, default=10.0)
    parser.add_argument('--json', help='write the stage tables here')
    parser.add_argument('--events', help='write the raw events here (RATE in the name: {rate})')
    parser.add_argument('--executor', help='ACTUATOR_ROS_EXECUTOR for every process (experiments)')
    args = parser.parse_args(argv)
    results = {}
    for rate in args.rate:
        load = os.getloadavg()[0]
        env = None
        if args.executor:
            import bench_latency
            env = dict(bench_latency.latency_env(), ACTUATOR_ROS_EXECUTOR=args.executor)
        events = run_traced(rate, args.duration, env)
        if args.events:
            pathlib.Path(args.events.format(rate=rate)).write_text(json.dumps(events))
        frames = follow_frames(events)
        table, cpu = stage_table(frames), cpu_per_frame_us(events, frames)
        print_table(rate, table, cpu, load)
        results[str(rate)] = {'load': load, 'frames': len(frames), 'stages': table, 'cpu': cpu}
    if args.json:
        pathlib.Path(args.json).write_text(json.dumps(results, indent=1))
    return 0


if __name__ == '__main__':
    if '--node' in sys.argv[1:2]:
        rest = sys.argv[2:]
        split = rest.index('--')
        opts = dict(zip(rest[1:split:2], rest[2:split:2]))
        sys.exit(traced_main(rest[0], opts['--out'], rest[split + 1:]) or 0)
    sys.exit(main())
