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

"""`ros2 run actuator_bringup experiment`: the paper's closed loop over DDS, recorded.

Starts the recorder, the plant (with its camera), the angle estimator and the
controller as four separate processes (what `ros2 run` starts, resolved with
executables.resolve_executable), each with its package's parameter file and
one generated from the scenario, all in one namespace (`--namespace`) and in
a ROS domain of their own (a free one, isolation.choose_domain, unless
`--domain-id` joins a given one); waits until every node is up and the
recorder has subscribed to every topic (runner_node); publishes the
scenario's reference on `actuator/angle_ref` (a step, a ramp or a staircase:
reference_plan, which never publishes a level above the reachable maximum);
after the duration stops everything (SIGINT, SIGTERM, SIGKILL with
timeouts), then writes a CSV, the metrics (JSON) and a plot into the bag
directory (run_report), with the comparison scenarios run the same way, and
prints the tables: by default the staircase of the operator controller, the
previous-model stand-in and the baseline PI over DDS (per step, with their
headless twins and a headless sweep of the true E), then Fig. 14 with real
model error (scenario robust_exact). On start and on exit it
removes what dead runs left behind (cleanup: run directories in the temp
directory, Fast DDS shared-memory files without a living owner).

`--bench` starts the bench instead of the plant (camera, estimator,
controller, regulator driver: graphs.bench_graph, the nodes of
bench.bench_nodes); `--dry-run` rehearses it without hardware, replaying a
video (written into the run directory from plant_sim renders of known
angles unless `--video` names one) through the regulator's `dry_run`
backend. The recording, metrics and plots are the same, on the estimated
angle (a bench has no ground truth).
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
import signal
import sys
import time
from pathlib import Path

from actuator_bringup import cleanup, run_report
from actuator_bringup.graphs import (BENCH, DRY_RUN, SIM, BenchOptionError, BenchOptions,
                                     bench_graph, bench_options, not_ready, sim_graph)
# The simulation's command lines, for harnesses that start the nodes themselves
# (tests/test_cross_host.py): re-exported under their earlier names.
from actuator_bringup.graphs import node_commands  # noqa: F401
from actuator_bringup.graphs import sim_record_command as record_command  # noqa: F401
from actuator_bringup.isolation import (IsolationError, check_domain_id,
                                        experiment_environment, normalize_namespace,
                                        select_domain)
from actuator_bringup.at_rest import REST_MAX_S, REST_TOLERANCE_PA, REST_WINDOW_S
from actuator_bringup.scenario import ScenarioError, available_scenarios, load_scenario
from actuator_ros_utils.topics import ANGLE_REF

READY_TIMEOUT_S = 30.0
REFERENCE_REPEAT_S = 0.5
#: After a change the reference goes out again CHANGE_REPEATS times, CHANGE_REPEAT_S apart:
#: the controller subscribes best effort (REP 2003), and a step whose first message a
#: loaded machine drops would otherwise reach it only with the next REFERENCE_REPEAT_S.
CHANGE_REPEAT_S = 0.05
CHANGE_REPEATS = 3
#: The least rest before the step (the plots show it), and the window of at_rest's rule.
PRE_STEP_S = REST_WINDOW_S
#: The main job; on a bench one step (a staircase to the maximum is for a rig you know).
DEFAULT_SCENARIO, DEFAULT_BENCH_SCENARIO = 'staircase', 'paper'
#: The video a dry run writes into its run directory when none is given (truth beside it).
REHEARSAL_VIDEO = 'rehearsal.avi'


class ExperimentError(RuntimeError):
    pass


#: The grasp scenario (actuator_bringup.grasp_experiment, docs/grip.md): not a YAML scenario.
GRASP_SCENARIO = 'grasp'


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog='ros2 run actuator_bringup experiment',
        description='Run a closed-loop experiment (plant, estimator, controller as separate '
                    'processes over DDS), record it into <out>/<scenario>/ and write CSV, '
                    'metrics and plots next to the bag.')
    parser.add_argument('--scenario', default=None,
                        help='scenario name (config/scenario_<name>.yaml) or a YAML path; '
                             f'default: {DEFAULT_SCENARIO} (the operator controller over the '
                             'range, compared with the previous-model stand-in and the baseline '
                             'PI, then Fig. 14 with real model error); with --bench or '
                             f'--dry-run: {DEFAULT_BENCH_SCENARIO} (one step)')
    parser.add_argument('--duration', type=float, default=None, metavar='S',
                        help="seconds after the step (default: the scenario's duration_s; a "
                             'staircase lasts its levels x --dwell)')
    parser.add_argument('--dwell', type=float, default=None, metavar='S',
                        help="a staircase's seconds per level (default: the scenario's "
                             'dwell_s)')
    parser.add_argument('--out', default=None,
                        help='directory for the bags (default: ./bags); never overwritten')
    parser.add_argument('--compare', nargs='+', default=None, metavar='NAME2',
                        help="also run these scenarios and compare (default: the scenario's "
                             'compare_with: for staircase the stand-in and the PI, for paper '
                             'the baseline PI)')
    parser.add_argument('--no-compare', action='store_true',
                        help="run only --scenario (neither compare_with nor followed_by)")
    parser.add_argument('--domain-id', type=int, default=None, metavar='N',
                        help='join ROS domain N (default: a domain of its own that no other '
                             'participant on this host uses; ROS_DOMAIN_ID is not inherited)')
    parser.add_argument('--namespace', default='', metavar='NS',
                        help='namespace of every node, the recorder and the runner '
                             '(default: the root namespace)')
    parser.add_argument('--composed', action='store_true',
                        help='estimator and controller in one process (actuator_bringup '
                             'estimator_controller): the angle reaches the controller without '
                             'a middleware hop (docs/latency.md)')
    parser.add_argument('--storage', choices=('mcap', 'sqlite3'), default='mcap')
    parser.add_argument('--no-images', action='store_true',
                        help='do not record camera/image_raw (much smaller bags)')
    parser.add_argument('--image-decimation', type=int, default=None, metavar='N',
                        help='record every N-th camera frame (default: from the scenario)')
    parser.add_argument('--name', default=None,
                        help='bag directory name of the (first) run (default: the scenario '
                             'name; a timestamp is appended if it exists)')
    parser.add_argument('--list', action='store_true', help='list the scenarios and exit')
    parser.add_argument('--reference', type=float, default=None, metavar='RAD',
                        help="the step's (or ramp's) reference angle [rad] (default: the "
                             "scenario's reference_rad); above the reachable maximum it is "
                             'refused with the reason')
    bench = parser.add_argument_group(
        'bench', 'camera, estimator, controller and regulator driver instead of the plant '
                 '(docs/bench.md); metrics on the estimated angle')
    bench.add_argument('--bench', action='store_true',
                       help='run on the bench: the camera --device, the regulator on --port '
                            '(serial backend)')
    bench.add_argument('--dry-run', action='store_true',
                       help='rehearse the bench graph without hardware: replay --video and '
                            "use the regulator's dry_run backend (implies --bench)")
    bench.add_argument('--device', default=None, metavar='DEV',
                       help='bench camera: index, /dev/video*, /dev/v4l/by-id/... (default: '
                            "camera.yaml's, 0)")
    bench.add_argument('--port', default=None, metavar='PORT',
                       help="regulator microcontroller's serial port (default: "
                            "regulator.yaml's, /dev/ttyACM0)")
    bench.add_argument('--video', default=None, metavar='FILE',
                       help='dry run: the video file or image folder to replay (default: '
                            f'write {REHEARSAL_VIDEO} of plant_sim renders with known angles '
                            'into the run directory)')
    bench.add_argument('--frame-rate', type=float, default=None, metavar='HZ',
                       help="camera (or replay) rate, also the controller's sample period "
                            "(default: a video file's own rate, else camera.yaml's, 10 Hz)")
    bench.add_argument('--estimator-params', default=None, metavar='FILE',
                       help='estimator parameter file applied after estimator.yaml (the '
                            'calibration from `ros2 run angle_estimator calibrate`)')
    return parser


def unique_dir(parent: Path, name: str) -> Path:
    """parent/name, or parent/name_<timestamp> if that exists (never overwrites)."""
    path = parent / name
    if path.exists():
        path = parent / f'{name}_{time.strftime("%Y%m%d-%H%M%S")}'
        suffix = 1
        while path.exists():
            path = parent / f'{name}_{time.strftime("%Y%m%d-%H%M%S")}_{suffix}'
            suffix += 1
    return path


def _check_running(procs, when: str) -> None:
    dead = [p for p in procs if not p.running()]
    if dead:
        raise ExperimentError(f'{dead[0].name} {when} (code {dead[0].proc.returncode}):\n'
                              f'{dead[0].log_tail()}')


def _check_crosstalk(driver, env: dict) -> None:
    lines = driver.crosstalk()
    if lines:
        raise ExperimentError(
            f'cross-talk in ROS domain {env["ROS_DOMAIN_ID"]}: ' + '; '.join(lines)
            + '. Another experiment or node publishes in this domain and namespace: use '
              'another --namespace, or leave out --domain-id to get a domain of its own')


def _wait_until_ready(driver, procs, graph, env: dict) -> None:
    deadline = time.monotonic() + READY_TIMEOUT_S
    while True:
        driver.spin_for(0.1)
        _check_running(procs, 'exited early')
        waiting = not_ready(graph, driver)
        if not waiting:
            _check_crosstalk(driver, env)
            return
        if time.monotonic() > deadline:
            received = ', '.join(f'{t}: {n}' for t, n in driver.received.items())
            raise ExperimentError(
                f'nodes not ready after {READY_TIMEOUT_S:.0f} s ({"; ".join(waiting)}; messages '
                f'received: {received}; {ANGLE_REF} subscribers: '
                f'{driver.subscribers(ANGLE_REF)})')


def _rest_before_step(driver, procs, graph, env: dict, log=print) -> None:
    """Hold reference 0 until the loop has run PRE_STEP_S without a break, and is at rest.

    A controller that froze meanwhile (its commands not seen applied, on a loaded
    machine) or holds its first command again would start the first step from another
    state than a loop at rest: the wait starts again once it runs, within READY_TIMEOUT_S.
    At rest: its commands of the last at_rest.REST_WINDOW_S moved by at most
    at_rest.REST_TOLERANCE_PA; after REST_MAX_S of a running loop the step comes anyway,
    and the log says how far the commands still moved.
    """
    deadline = time.monotonic() + READY_TIMEOUT_S
    start = time.monotonic()
    while True:
        running_s = time.monotonic() - start
        if running_s >= PRE_STEP_S and driver.commands_at_rest():
            return
        if running_s >= REST_MAX_S:
            log(f'the commands at reference 0 still moved by {driver.commands_span_pa():.0f} Pa '
                f'over {REST_WINDOW_S:g} s after {REST_MAX_S:g} s (at rest: '
                f'{REST_TOLERANCE_PA:g} Pa): the first step starts anyway')
            return
        driver.spin_for(0.05)
        if all(driver.loop_running(n) for n in graph.controlling):
            continue
        if time.monotonic() > deadline:
            raise ExperimentError(
                f'the control loop did not run {PRE_STEP_S:g} s without a break within '
                f'{READY_TIMEOUT_S:.0f} s: {"; ".join(not_ready(graph, driver))}')
        _wait_until_ready(driver, procs, graph, env)
        start = time.monotonic()


def _check_hardware(driver) -> None:
    faults = driver.faults()
    if faults:
        raise ExperimentError('a driver reports ERROR, run stopped: ' + '; '.join(faults))


def with_rehearsal_video(bench: BenchOptions, run_dir: Path, log=print) -> BenchOptions:
    """Give a dry run without --video a video: one of plant_sim renders written into run_dir."""
    if not bench.dry_run or bench.video:
        return bench
    from dataclasses import replace

    from actuator_bringup.bench import write_rehearsal_video
    video = run_dir / REHEARSAL_VIDEO
    truth = write_rehearsal_video(video, rate_hz=bench.frame_rate_hz)
    log(f'dry run: {len(truth)} frames of known angles '
        f'({", ".join(f"{a:g}" for a in dict.fromkeys(truth))} rad) at '
        f'{bench.frame_rate_hz:g} Hz -> run/{REHEARSAL_VIDEO} (looped)')
    return replace(bench, video=str(video))


def publish_plan(driver, plan, check=lambda: None, clock=time.monotonic) -> None:
    """Publish plan.value(t) from t = 0 (now) to plan.duration_s.

    It is published at every change of the value (a staircase's step times, a ramp's
    RAMP_PUBLISH_S ticks), CHANGE_REPEATS more times CHANGE_REPEAT_S apart after each
    change, and at least every REFERENCE_REPEAT_S; `check()` runs between publications
    (it raises to stop the run).
    """
    start = clock()
    value, changed_s = None, 0.0
    while True:
        now = clock() - start
        if now >= plan.duration_s:
            return
        current = plan.value(now)
        if current != value:
            value, changed_s = current, now
        driver.publish_reference(current)
        check()
        wake = min(now + REFERENCE_REPEAT_S, plan.next_change_s(now), plan.duration_s)
        if now < changed_s + (CHANGE_REPEATS - 0.5) * CHANGE_REPEAT_S:
            wake = min(wake, now + CHANGE_REPEAT_S)
        driver.spin_for(max(0.0, wake - (clock() - start)))


def run_scenario(scenario, out_dir: Path, env: dict, storage: str = 'mcap',
                 log=print, name: str | None = None, namespace: str = '',
                 bench: BenchOptions | None = None, plan=None, composed: bool = False) -> Path:
    """Run one scenario (on the bench if `bench`); returns its bag directory.

    plan: the reference_plan.ReferencePlan to publish (default: the scenario's).
    composed: estimator and controller in one process (graphs.compose).
    """
    from actuator_bringup.reference_plan import plan_reference
    plan = plan or plan_reference(scenario, bench=bench is not None)
    from actuator_bringup.processes import ManagedProcess, stop_all
    from actuator_bringup.runner_node import RunnerNode
    bag_dir = unique_dir(out_dir, name or scenario.name)
    out_dir.mkdir(parents=True, exist_ok=True)
    run_dir = cleanup.make_run_dir(scenario.name)
    child_env = dict(env)
    child_env.setdefault('ROS_LOG_DIR', str(run_dir / 'ros_log'))   # rcl's log files
    procs, driver, graph, failure, keep = {}, None, None, None, run_dir
    try:
        if bench is None:
            graph = sim_graph(scenario, run_dir, bag_dir, storage, namespace, composed)
        else:
            graph = bench_graph(scenario, run_dir, bag_dir, with_rehearsal_video(bench, run_dir,
                                                                                 log),
                                storage, namespace, composed)
        # Everything starts at once: readiness below waits for the recorder's
        # subscriptions, and a process that fails to start is reported there.
        procs['recorder'] = ManagedProcess('recorder', graph.recorder, child_env,
                                           run_dir / 'recorder.log')
        for node, argv in graph.nodes.items():
            procs[node] = ManagedProcess(node, argv, child_env, run_dir / f'{node}.log')
        driver = RunnerNode(env, namespace, graph.received, graph.publishers, graph.watched,
                            graph.controlling)
        _wait_until_ready(driver, list(procs.values()), graph, env)
        log(f'[{scenario.name}] all nodes up; reference once the loop is at rest (at least '
            f'{PRE_STEP_S:g} s, at most {REST_MAX_S:g} s), then {plan.duration_s:g} s')
        _rest_before_step(driver, list(procs.values()), graph, env, log)
        publish_plan(driver, plan, lambda: (_check_running(list(procs.values()),
                                                           'died during the run'),
                                            _check_crosstalk(driver, env),
                                            _check_hardware(driver)))
    except ExperimentError as exc:
        failure = exc   # raised again below, with where the logs were kept
    finally:
        if driver is not None:
            driver.close()
        results = {}
        for stage in (graph.stop_stages if graph else ()):
            results.update(stop_all([procs[n] for n in stage if n in procs]))
        if 'recorder' in procs:
            results.update(stop_all([procs['recorder']], sigint_timeout_s=15.0))
        for node, (code, sig) in results.items():
            if code not in (0, None) and sig != 'SIGINT':
                log(f'[{scenario.name}] warning: {node} exit code {code}'
                    + (f' after {sig}' if sig else ' (it exited by itself)'))
        keep = bag_dir / 'run' if bag_dir.is_dir() else unique_dir(out_dir,
                                                                   f'{bag_dir.name}_logs')
        shutil.copytree(run_dir, keep, dirs_exist_ok=True)
        keep.chmod(0o755)
        shutil.rmtree(run_dir, ignore_errors=True)
        if not bag_dir.is_dir():
            log(f'[{scenario.name}] no bag was written; logs in {keep}')
    if failure is not None:
        raise ExperimentError(f'{failure}; logs in {keep}') from failure
    return bag_dir


def clean_leftovers(when: str) -> str:
    """Remove dead runs' directories and dead participants' shared memory; what was done."""
    dirs = cleanup.clean_run_dirs()
    shm = cleanup.clean_shm()
    done = []
    if shm.removed:
        done.append(f'{len(shm.removed)} Fast DDS shared-memory files of dead participants '
                    f'({shm.freed_bytes / 1e6:.1f} MB)')
    if dirs:
        done.append(f'{len(dirs)} run directories of killed runners')
    return f'experiment: {when}: removed ' + ' and '.join(done) if done else ''


def _interrupt(_signum, _frame):
    raise KeyboardInterrupt


def main(args=None) -> int:
    opts = build_parser().parse_args(sys.argv[1:] if args is None else args)
    signal.signal(signal.SIGTERM, _interrupt)   # SIGTERM stops the children like Ctrl-C
    if opts.list:
        for name in available_scenarios():
            print(f'{name:<14} {load_scenario(name).description.splitlines()[0][:70]}')
        print(f'{GRASP_SCENARIO:<14} close on objects, a staircase of force set points, release')
        return 0
    if opts.scenario == GRASP_SCENARIO:   # its own driver: force set points, not an angle plan
        from actuator_bringup import grasp_experiment
        return grasp_experiment.main(['--out', opts.out or str(Path.cwd() / 'bags'),
                                      '--storage', opts.storage]
                                     + ([] if opts.domain_id is None
                                        else ['--domain-id', str(opts.domain_id)]))
    reservation = None
    try:
        namespace = normalize_namespace(opts.namespace)
        if opts.domain_id is not None:
            check_domain_id(opts.domain_id)
        bench = bench_options(opts.bench, opts.dry_run, opts.device, opts.port, opts.video,
                              opts.frame_rate, opts.estimator_params)
        first = load_scenario(opts.scenario or (DEFAULT_SCENARIO if bench is None
                                                else DEFAULT_BENCH_SCENARIO))
        # A bench run is compared only on request: the scenario's compare_with is for
        # simulation, where a second run costs nothing.
        compare = [] if opts.no_compare else (opts.compare or
                                               (list(first.compare_with) if bench is None
                                                else []))
        followed = [] if opts.no_compare or bench is not None else list(first.followed_by)
        group = [_apply_options(s, opts, bench) for s in
                 [first] + [load_scenario(n) for n in compare]]
        after = [_apply_options(load_scenario(n), opts, bench, follow=True) for n in followed]
        plans = {id(s): _plan(s, bench) for s in group + after}
        for s in group + after:
            print(f'[{s.name}] {plans[id(s)][0].describe()}', flush=True)
        out_dir = Path(opts.out) if opts.out else Path.cwd() / 'bags'
        note = clean_leftovers('at start')
        if note:
            print(note, flush=True)
        domain_id, reservation, how = select_domain(opts.domain_id)
        env = experiment_environment(domain_id)
        shell_domain = os.environ.get('ROS_DOMAIN_ID')
        print(f'experiment: ROS domain {domain_id} ({how})'
              + (f' [ROS_DOMAIN_ID={shell_domain} of the shell not used]'
                 if shell_domain not in (None, str(domain_id)) and opts.domain_id is None
                 else '')
              + f', namespace {namespace or "/"}, transport profile '
              f'{env.get("FASTRTPS_DEFAULT_PROFILES_FILE", "-")}', flush=True)
        if bench is not None:
            print(describe_bench(bench), flush=True)
        results, singles = [], []
        for i, scenario in enumerate(group + after):
            plan, params = plans[id(scenario)]
            bag_dir = run_scenario(scenario, out_dir, env, opts.storage,
                                   log=lambda m: print(m, flush=True),
                                   name=opts.name if i == 0 else None, namespace=namespace,
                                   bench=bench, plan=plan, composed=opts.composed)
            done = run_report.analyse_run(scenario, bag_dir, namespace, _mode(bench),
                                          _truth_csv(bench, bag_dir),
                                          log=lambda m: print(m, flush=True), plan=plan,
                                          params=params if bench is None else None)
            (results if i < len(group) else singles).append(done)
            print(f'[{scenario.name}] bag, CSV, metrics.json and plot in {bag_dir}', flush=True)
    except (ScenarioError, BenchOptionError, ExperimentError, IsolationError, LookupError,
            OSError) as exc:
        print(f'experiment: {exc}', file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print('experiment: interrupted; every process was stopped', file=sys.stderr)
        return 130
    finally:
        if reservation is not None:
            reservation.release()
        note = clean_leftovers('at exit')
        if note:
            print(note, flush=True)
    run_report.report(results, log=lambda m: print(m, flush=True))
    for single in singles:
        run_report.report_single(single, log=lambda m: print(m, flush=True))
    if _mode(bench) == DRY_RUN:
        print("dry run: the angles are the video's and do not answer the pressure: the figures "
              'check the graph, not the controller')
    return 0


def describe_bench(bench: BenchOptions) -> str:
    """One line saying what a bench run drives."""
    rate = f'{bench.frame_rate_hz:g} Hz (controller sample period {1.0 / bench.frame_rate_hz:g} s)'
    calibration = f', estimator calibration {bench.estimator_params}' if bench.estimator_params \
        else ''
    if bench.dry_run:
        video = bench.video or f'{REHEARSAL_VIDEO} (written into the run directory)'
        return (f'experiment: dry run: camera replays {video} at {rate}, regulator backend '
                f'dry_run (no hardware){calibration}')
    return (f'experiment: bench: camera {bench.device} at {rate}, regulator serial on '
            f'{bench.port}{calibration}')


def _mode(bench) -> str:
    return SIM if bench is None else (DRY_RUN if bench.dry_run else BENCH)


def _truth_csv(bench, bag_dir: Path):
    """Return the known angles of a dry run's video: the one it wrote, or <video>.csv beside it."""
    if bench is None or not bench.dry_run:
        return None
    return (Path(f'{bench.video}.csv') if bench.video
            else bag_dir / 'run' / f'{REHEARSAL_VIDEO}.csv')


def _plan(scenario, bench):
    """(ReferencePlan, LoopParameters) of a scenario (ScenarioError if out of reach)."""
    from actuator_bringup.reference_plan import loop_parameters, plan_reference
    params = loop_parameters(scenario)
    return plan_reference(scenario, params, bench=bench is not None), params


def _apply_options(scenario, opts, bench=None, follow=False):
    """Return the scenario with the command line's changes.

    follow: a run after the comparison (its own duration and reference: only the
    recording options apply).
    """
    changes = {}
    if not follow:
        changes.update(_reference_options(scenario, opts))
    if opts.no_images:
        changes['record_images'] = False
    if opts.image_decimation is not None:
        if opts.image_decimation < 1:
            raise ScenarioError('--image-decimation must be >= 1')
        changes['image_decimation'] = opts.image_decimation
    if bench is not None:   # its bag, CSV and metrics say where it ran
        changes['name'] = f'{scenario.name}_{"dry_run" if bench.dry_run else "bench"}'
    return scenario.replace(**changes) if changes else scenario


def _reference_options(scenario, opts) -> dict:
    """Return --duration, --reference, --dwell as changes of the scenario.

    ScenarioError if they do not fit its kind.
    """
    changes = {}
    staircase = scenario.kind == 'staircase'
    if staircase and (opts.duration is not None or opts.reference is not None):
        raise ScenarioError(f'{scenario.name} is a staircase (its levels x dwell_s): '
                            '--duration and --reference are for a step or ramp; use --dwell S')
    if opts.dwell is not None:
        if not staircase:
            raise ScenarioError(f'--dwell: {scenario.name} is a {scenario.kind}, not a '
                                'staircase (use --duration)')
        if not (math.isfinite(opts.dwell) and opts.dwell > 0):
            raise ScenarioError(f'--dwell must be > 0, got {opts.dwell}')
        changes.update(dwell_s=opts.dwell, duration_s=opts.dwell * len(scenario.levels))
    if opts.duration is not None:
        if opts.duration <= 0:
            raise ScenarioError(f'--duration must be > 0, got {opts.duration}')
        changes['duration_s'] = opts.duration
        if scenario.ramp_s > opts.duration:
            changes['ramp_s'] = opts.duration
    if opts.reference is not None:
        if not (math.isfinite(opts.reference) and opts.reference >= 0.0):
            raise ScenarioError(f'--reference must be a finite angle >= 0 rad, got '
                                f'{opts.reference}')
        changes['reference_rad'] = opts.reference
    return changes


if __name__ == '__main__':
    sys.exit(main())
