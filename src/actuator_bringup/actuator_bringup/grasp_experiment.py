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

"""The grasp scenario over DDS: close on an object, a staircase of force set points, release.

`experiment --scenario grasp` (or `python -m actuator_bringup.grasp_experiment`)
runs, for each object case, the real executables as separate processes in
a free ROS domain: the plant with the object (plant_sim, object_*
parameters), the angle estimator on its images, the grasp node
(operator_controller grasp) and the recorder (actuator_bags record) of the
grasp topics, without images. A driver node publishes the angle reference,
the force set points and the grasp switch: angle reference 0 until the loop
runs, then grasp with the reference at the contact angle + 1 rad and the
first set point, the next set points HOLD_S apart from the contact on,
then release (reference 0). From the bag it writes <case>/grasp.csv,
metrics.json and grasp.png (angle, pressure, estimated and true force,
contact) and prints a table.

Metrics (docs/grip.md, "Grasp over DDS"), on the bag's receive times:
contact delay (the first true-force sample > 0 to the first contact=true),
per force step the settling time to +-5 % of the set point and the overshoot
past it in % of the step (on the 10 Hz true force: a peak between frames is
not seen; the headless runs record it at 1 ms), and the estimate's error
over the last second of each step.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from actuator_model import TABLE1
from actuator_model.grip import head_on_disc
from actuator_model.rig import NOMINAL_DEAD_ZONE_PA
from actuator_ros_utils import topics

#: Force set points [N] and how long each is held [s].
FORCE_STEPS_N = (0.2e-3, 0.4e-3, 0.6e-3, 0.3e-3)
HOLD_S = 2.5
FORCE_LIMIT_N = 1.0e-3
#: Free samples above this angle count for the no-contact noise (docs/grip.md) [rad].
FREE_ANGLE_RAD = 0.3
RECORDED = (topics.ANGLE, topics.ANGLE_REF, topics.ANGLE_TRUE, topics.PRESSURE_TRUE,
            topics.PRESSURE_CMD, topics.GRIP_FORCE_TRUE, topics.GRIP_FORCE, topics.CONTACT,
            topics.GRIP_FORCE_REF,
            topics.GRASP)


@dataclass(frozen=True)
class ObjectCase:
    """One object (met head-on at contact_angle_rad) and one true plant (SI units).

    present=False: no object (the grasp approaches contact_angle_rad + 1 rad
    and tracks it); youngs_ratio and dead_zone_pa: the true plant's E (times
    Table 1's) and dead zone, the controller keeping the nominal ones.
    """

    name: str
    contact_angle_rad: float
    radius_m: float = 1e-3
    stiffness_n_per_m: float = math.inf
    youngs_ratio: float = 1.0
    dead_zone_pa: float = NOMINAL_DEAD_ZONE_PA
    force_steps_n: tuple = FORCE_STEPS_N
    present: bool = True

    def plant_args(self) -> list:
        args = []
        if self.youngs_ratio != 1.0:
            args += ['-p', f'youngs_modulus_pa:={TABLE1.youngs_modulus_pa * self.youngs_ratio}']
        if self.dead_zone_pa != NOMINAL_DEAD_ZONE_PA:
            args += ['-p', f'dead_zone_pa:={float(self.dead_zone_pa)}']
        if not self.present:
            return args
        obj = head_on_disc(self.contact_angle_rad, self.radius_m, TABLE1.length_m)
        args += ['-p', 'object_enabled:=true', '-p', f'object_along_m:={obj.centre_along_m}',
                 '-p', f'object_lateral_m:={obj.centre_lateral_m}',
                 '-p', f'object_radius_m:={obj.radius_m}']
        if not math.isinf(self.stiffness_n_per_m):
            args += ['-p', 'object_rigid:=false',
                     '-p', f'object_stiffness_n_per_m:={self.stiffness_n_per_m}']
        return args


CASES = (ObjectCase('rigid_2rad', 2.0), ObjectCase('soft10_1p4rad', 1.37, stiffness_n_per_m=10.0),
         ObjectCase('soft2_2p8rad', 2.83, 0.6e-3, 2.0))


def _commands(case: ObjectCase, bag_dir: Path, storage: str) -> dict:
    from actuator_bringup.executables import resolve_executable
    from actuator_bringup.graphs import record_command
    return {
        'recorder': record_command(RECORDED, bag_dir, storage, images=False),
        'plant': [resolve_executable('plant_sim', 'plant'), '--ros-args', *case.plant_args()],
        'estimator': [resolve_executable('angle_estimator', 'estimator'), '--ros-args'],
        'grasp': [resolve_executable('operator_controller', 'grasp'), '--ros-args',
                  '-p', f'grasp.force_limit_n:={FORCE_LIMIT_N}'],
    }


def run_case(case: ObjectCase, out_dir: Path, env: dict, storage: str = 'mcap',
             log=print) -> Path:
    """Run one object case over DDS; return its bag directory."""
    from std_msgs.msg import Bool, Float64

    from actuator_bringup.processes import ManagedProcess, stop_all
    from actuator_bringup.runner_node import RunnerNode
    from actuator_ros_utils.qos import STATE_PUB_QOS, STATE_SUB_QOS
    case_dir = out_dir / case.name
    case_dir.mkdir(parents=True, exist_ok=True)
    bag_dir = case_dir / 'bag'
    procs, driver = {}, None
    try:
        for name, argv in _commands(case, bag_dir, storage).items():
            procs[name] = ManagedProcess(name, argv, env, case_dir / f'{name}.log')
        driver = RunnerNode(env, '', received=(topics.PRESSURE_CMD,), publishers={})
        node = driver.node
        force_pub = node.create_publisher(Float64, topics.GRIP_FORCE_REF, STATE_PUB_QOS)
        grasp_pub = node.create_publisher(Bool, topics.GRASP, STATE_PUB_QOS)
        contact = []
        node.create_subscription(Bool, topics.CONTACT, lambda m: contact.append(m.data),
                                 STATE_SUB_QOS)

        def ready():
            return (driver.received[topics.PRESSURE_CMD] >= 10
                    and all(driver.recorder_has(t) for t in RECORDED)
                    and force_pub.get_subscription_count() and grasp_pub.get_subscription_count())
        deadline = time.monotonic() + 60.0
        while not ready():
            if time.monotonic() > deadline or not all(p.running() for p in procs.values()):
                raise RuntimeError(f'{case.name}: the graph did not come up (logs in {case_dir})')
            driver.publish_reference(0.0)
            driver.spin_for(0.2)
        force_pub.publish(Float64(data=case.force_steps_n[0]))
        driver.publish_reference(case.contact_angle_rad + 1.0)
        grasp_pub.publish(Bool(data=True))
        deadline = time.monotonic() + 15.0
        while case.present and not any(contact) and time.monotonic() < deadline:
            driver.spin_for(0.05)
        if case.present and not any(contact):
            log(f'[grasp {case.name}] no contact within 15 s')
        driver.spin_for(HOLD_S)
        for force in case.force_steps_n[1:]:
            force_pub.publish(Float64(data=force))
            driver.spin_for(HOLD_S)
        driver.publish_reference(0.0)
        grasp_pub.publish(Bool(data=False))
        driver.spin_for(2.0)
    finally:
        if driver is not None:
            driver.close()
        stop_all([procs[n] for n in ('grasp', 'estimator', 'plant') if n in procs])
        if 'recorder' in procs:
            stop_all([procs['recorder']], sigint_timeout_s=15.0)
    return bag_dir


def read_bag(bag_dir: Path) -> dict:
    """Return recorded topic -> (receive times [s], values) of the Float64 / Bool topics."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore
    out = {}
    with AnyReader([Path(bag_dir)], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        for connection, stamp, raw in reader.messages():
            msg = reader.deserialize(raw, connection.msgtype)
            t, v = out.setdefault(connection.topic.lstrip('/'), ([], []))
            t.append(stamp * 1e-9)
            v.append(float(msg.data))
    return {k: (np.array(t), np.array(v)) for k, (t, v) in out.items()}


def metrics(data: dict) -> dict:
    """Return the module docstring's figures from read_bag's arrays (SI units)."""
    tf, ff = data[topics.GRIP_FORCE_TRUE]
    tc, cc = data[topics.CONTACT]
    te, fe = data[topics.GRIP_FORCE]
    tr, fr = data[topics.GRIP_FORCE_REF]
    tg, gg = data[topics.GRASP]
    touch = tf[ff > 0.0][0] if np.any(ff > 0.0) else math.nan
    contact = tc[cc > 0.5][0] if np.any(cc > 0.5) else math.nan
    release = tg[gg < 0.5][-1] if np.any(gg < 0.5) else tf[-1]
    starts = [max(contact, tr[0])] + list(tr[1:])
    ends = starts[1:] + [release]
    steps = []
    for i, (start, end, target) in enumerate(zip(starts, ends, fr)):
        previous = 0.0 if i == 0 else fr[i - 1]
        inside = (tf >= start) & (tf < end)
        t, f = tf[inside] - start, ff[inside]
        outside = np.abs(f - target) > 0.05 * target
        settle = 0.0 if not outside.any() else (
            math.inf if outside[-1] else float(t[np.flatnonzero(outside)[-1] + 1]))
        sign = 1.0 if target >= previous else -1.0
        overshoot = max(0.0, float(np.max(sign * (f - target)))) / abs(target - previous)
        last = (te >= end - 1.0) & (te < end)
        true_last = (tf >= end - 1.0) & (tf < end)
        error = abs(fe[last].mean() - ff[true_last].mean()) / ff[true_last].mean()
        steps.append({'set_point_n': float(target), 'settling_time_s': settle,
                      'overshoot_fraction': overshoot, 'estimate_error_fraction': float(error)})
    after = tf >= release + 1.5
    return {'contact_delay_s': float(contact - touch), 'steps': steps,
            'peak_true_force_n': float(ff.max()),
            'peak_command_pa': float(data[topics.PRESSURE_CMD][1].max()),
            'released': bool(after.any() and np.all(ff[after] == 0.0))}


def write_outputs(case_dir: Path, data: dict, figures: dict) -> None:
    """Write grasp.csv on the true force's times (the others held), metrics.json, grasp.png."""
    base, _ = data[topics.GRIP_FORCE_TRUE]
    columns = [topics.ANGLE, topics.ANGLE_TRUE, topics.PRESSURE_TRUE, topics.PRESSURE_CMD,
               topics.GRIP_FORCE_TRUE, topics.GRIP_FORCE, topics.CONTACT, topics.GRIP_FORCE_REF]
    table = [base - base[0]]
    for name in columns:
        t, v = data[name]
        index = np.clip(np.searchsorted(t, base, side='right') - 1, 0, len(t) - 1)
        table.append(np.where(base >= t[0], v[index], np.nan))
    header = 'time_s,' + ','.join(c.replace('/', '_') for c in columns)
    np.savetxt(case_dir / 'grasp.csv', np.column_stack(table), delimiter=',', header=header,
               comments='')
    (case_dir / 'metrics.json').write_text(json.dumps(figures, indent=2))
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    t0 = min(t[0] for t, _ in data.values() if len(t))
    fig, axes = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    for name, label in ((topics.ANGLE, 'estimated'), (topics.ANGLE_TRUE, 'true')):
        axes[0].plot(data[name][0] - t0, data[name][1], label=label)
    axes[0].set_ylabel('angle [rad]')
    axes[1].plot(data[topics.PRESSURE_TRUE][0] - t0, data[topics.PRESSURE_TRUE][1] / 1e3,
                 label='chamber')
    axes[1].step(data[topics.PRESSURE_CMD][0] - t0, data[topics.PRESSURE_CMD][1] / 1e3,
                 where='post', label='command')
    axes[1].set_ylabel('pressure [kPa]')
    for name, label in ((topics.GRIP_FORCE_TRUE, 'true'), (topics.GRIP_FORCE, 'estimated'),
                        (topics.GRIP_FORCE_REF, 'set point')):
        axes[2].step(data[name][0] - t0, data[name][1] * 1e3, where='post', label=label)
    axes[2].set_ylabel('force [mN]')
    axes[3].step(data[topics.CONTACT][0] - t0, data[topics.CONTACT][1], where='post')
    axes[3].set_ylabel('contact')
    axes[3].set_xlabel('time [s]')
    for axis in axes[:3]:
        axis.legend(loc='upper right', fontsize='small')
    fig.tight_layout()
    fig.savefig(case_dir / 'grasp.png', dpi=90)
    plt.close(fig)


def free_metrics(data: dict) -> dict:
    """Figures of a run without an object: contact never reported, the estimate's spread, tracking.

    estimate_max_n, estimate_std_n: the largest published estimate (clipped
    at 0) and its spread while the grasp is asked and the last angle is at
    least FREE_ANGLE_RAD (docs/grip.md's noise floor: above the dead zone's
    edge, where the estimator has calibrated); tracking_error_rad: the
    largest |angle - reference| over the last second before the release
    (the approach ramp has ended).
    """
    tc, cc = data[topics.CONTACT]
    te, fe = data[topics.GRIP_FORCE]
    tg, gg = data[topics.GRASP]
    ta, ya = data[topics.ANGLE]
    tr, rr = data[topics.ANGLE_REF]
    start = tg[gg > 0.5][0]
    release = tg[gg < 0.5][-1] if np.any(gg < 0.5) else ta[-1]
    angle_index = np.clip(np.searchsorted(ta, te, side='right') - 1, 0, len(ta) - 1)
    asked = (te >= start) & (te < release) & (ya[angle_index] >= FREE_ANGLE_RAD)
    last = (ta >= release - 1.0) & (ta < release)
    index = np.searchsorted(tr, ta[last], side='right') - 1   # held between its samples
    reference = rr[np.clip(index, 0, len(rr) - 1)]
    return {'contact_reported': bool(np.any(cc[(tc >= start) & (tc < release)] > 0.5)),
            'estimate_max_n': float(fe[asked].max()) if asked.any() else math.nan,
            'estimate_std_n': float(fe[asked].std()) if asked.any() else math.nan,
            'tracking_error_rad': float(np.max(np.abs(ya[last] - reference))),
            'reference_rad': float(reference[-1]),
            'peak_command_pa': float(data[topics.PRESSURE_CMD][1].max())}


def format_table(results: dict) -> str:
    lines = ['| object | contact delay [s] | worst settling ±5 % [s] | worst overshoot [% of step]'
             ' | worst estimate error [%] | peak true force [mN] | released |',
             '|---|---:|---:|---:|---:|---:|---|']
    for name, m in results.items():
        steps = m['steps']
        lines.append(
            f"| {name} | {m['contact_delay_s']:.2f} | "
            f"{max(s['settling_time_s'] for s in steps):.2f} | "
            f"{100 * max(s['overshoot_fraction'] for s in steps):.1f} | "
            f"{100 * max(s['estimate_error_fraction'] for s in steps):.1f} | "
            f"{m['peak_true_force_n'] * 1e3:.3f} | {'yes' if m['released'] else 'NO'} |")
    return '\n'.join(lines)


def main(args=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--out', default='bags', help='output directory (default ./bags)')
    parser.add_argument('--case', action='append', choices=[c.name for c in CASES],
                        help='only this object case (repeatable; default: all)')
    parser.add_argument('--storage', default='mcap', choices=('mcap', 'sqlite3'))
    parser.add_argument('--domain-id', type=int, default=None)
    opts = parser.parse_args(sys.argv[1:] if args is None else args)
    from actuator_bringup.isolation import experiment_environment, select_domain
    domain_id, reservation, how = select_domain(opts.domain_id)
    results = {}
    try:
        env = experiment_environment(domain_id)
        print(f'grasp: ROS domain {domain_id} ({how})', flush=True)
        out_dir = Path(opts.out) / 'grasp'
        for case in [c for c in CASES if not opts.case or c.name in opts.case]:
            bag_dir = run_case(case, out_dir, env, opts.storage)
            data = read_bag(bag_dir)
            figures = metrics(data) if case.present else free_metrics(data)
            if case.present:
                results[case.name] = figures
            write_outputs(bag_dir.parent, data, figures)
            print(f'[grasp {case.name}] bag, grasp.csv, metrics.json and grasp.png in '
                  f'{bag_dir.parent}', flush=True)
    except (RuntimeError, OSError, KeyError) as exc:
        print(f'grasp: {exc}', file=sys.stderr)
        return 1
    finally:
        if reservation is not None:
            reservation.release()
    print(format_table(results))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
