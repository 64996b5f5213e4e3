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

"""From a recorded experiment bag to a CSV, step metrics and plots (no rclpy).

Signals are the Float64 topics of the contract (relative names, recorded as
`/<name>` in the root namespace, `/<ns>/<name>` in namespace <ns>): `actuator/angle` (estimate),
`plant/angle_true`, `actuator/angle_ref`, `actuator/pressure_cmd`,
`plant/pressure`, and on a bench the regulator driver's
`actuator/pressure_out` (what it sent) and `actuator/pressure_measured`.
Time is the bag's receive time, shifted so that t = 0 is the step: the
first reference message if the bag has one, else the first pressure
command, else the first message.

Metrics are plant_sim.metrics.step_metrics on the TRUE angle at its camera
samples (the ground truth the simulator publishes; on a bench, which has
none, the estimate), with the reference held at its last value before each
sample, and the peak of the COMMANDED pressure (what the controller asks the
regulator for, the input pressure of the paper's Fig. 13); `metric_signals`
names the two topics used, and metrics.json says so next to the figures.
Plots follow Figs. 12-14: angle with reference, pressure, and (when the
controller package provides it) the Lipschitz-norm estimate.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict
from pathlib import Path

import numpy as np
from actuator_bags import bag_export
from actuator_bags.bag_export import export_csv, held, relative_name  # noqa: F401 - API
from actuator_bags.bag_format import BagError
from actuator_ros_utils.topics import IMAGE, PRESSURE_MEASURED, PRESSURE_OUT

ANGLE_TRUE = 'plant/angle_true'
ANGLE_EST = 'actuator/angle'
ANGLE_REF = 'actuator/angle_ref'
PRESSURE_CMD = 'actuator/pressure_cmd'
PRESSURE = 'plant/pressure'
#: The pressure actually applied, best first: the simulator's, the sensor's, what was sent.
APPLIED_PRESSURES = (PRESSURE, PRESSURE_MEASURED, PRESSURE_OUT)
FLOAT64 = 'std_msgs/msg/Float64'
#: What the third panel shows (docs/controller.md, sections 7a and 8).
LIPSCHITZ_TITLE = ("eq. (15) from the records, ||A(N+dN) - AN||_Lip with the paper loop's "
                   'operators (K scheduled at the largest reference): a measure of dN\n'
                   '(the shipped loop has A = 0; its own counterpart is the slope spread, '
                   'docs/controller.md 7c, 8)')
#: Float64 signals of one run: topic (no leading '/') -> (time_s, values).
RunSignals = bag_export.Signals


def load_signals(bag_dir, name: str | None = None, namespace: str = '') -> RunSignals:
    """Read a run's bag in one pass: every Float64 topic and the camera frames' stamps.

    Time 0 is at the step (see the module doc); the frames' header stamps are
    `image_stamps_s`'s. namespace: the experiment's namespace; topic names are kept
    relative to it.
    """
    try:
        return bag_export.load_signals(bag_dir, name, t0_topics=(ANGLE_REF, PRESSURE_CMD),
                                       types=(FLOAT64,), namespace=namespace,
                                       header_topics=(IMAGE,))
    except bag_export.NothingToExport as exc:
        raise BagError(f'{bag_dir} has no Float64 messages to analyse') from exc


def image_stamps_s(signals: RunSignals):
    """Return the header stamps [s since t0] of the recorded camera frames, or None.

    The stamp is the frame's exposure (the plant renders the state of that
    instant); a bag records the frames it was told to keep (image decimation).
    None when the bag has no frame.
    """
    stamps = signals.stamps_s.get(IMAGE)
    return stamps if stamps is not None and stamps.size else None


def metric_signals(signals: RunSignals) -> dict:
    """{'angle': topic, 'pressure': topic or None}: what run_metrics computes on.

    The angle: the true one (simulation), else the estimate (a bench). The
    pressure peak: the command, else the regulator pressure.
    """
    angle = ANGLE_TRUE if signals.has(ANGLE_TRUE) else ANGLE_EST
    pressure = next((t for t in (PRESSURE_CMD, PRESSURE) if signals.has(t)), None)
    return {'angle': angle, 'pressure': pressure}


def run_metrics(signals: RunSignals, reference_rad: float | None = None):
    """plant_sim.metrics.StepMetrics of the run (see the module doc for what is used)."""
    from plant_sim.metrics import step_metrics
    used = metric_signals(signals)
    angle_topic, p_topic = used['angle'], used['pressure']
    if not signals.has(angle_topic):
        raise BagError(f'run {signals.name} has neither {ANGLE_TRUE} nor {ANGLE_EST}')
    t, y = signals.get(angle_topic)
    keep = t >= 0.0
    t, y = t[keep], y[keep]
    if signals.has(ANGLE_REF):
        r_last = float(signals.get(ANGLE_REF)[1][-1])
        ref = held(signals, ANGLE_REF, t, before=r_last)
    elif reference_rad is not None:
        ref = np.full(t.shape, float(reference_rad))
    else:
        raise BagError(f'run {signals.name}: no {ANGLE_REF} in the bag and no reference given')
    pressure = None if p_topic is None else pressure_at(signals, p_topic, t)
    t, unique = np.unique(t, return_index=True)
    return step_metrics(t, y[unique], ref[unique],
                        None if pressure is None else pressure[unique])


def pressure_at(signals: RunSignals, topic: str, t) -> np.ndarray:
    """Return `topic` held at the samples t [s] (0 before its first message), raised to peaks.

    Each sample is raised to the largest value in (t[i-1], t[i]]: a command
    issued between two camera samples counts for the peak.
    """
    return np.maximum(held(signals, topic, t, before=0.0), _peak_between(signals, topic, t))


def _peak_between(signals, topic, t):
    """Largest value of `topic` in (t[i-1], t[i]] for each sample (0 where none)."""
    tp, vp = signals.get(topic)
    out = np.zeros(t.shape)
    bounds = np.searchsorted(tp, t, side='right')
    start = 0
    for i, stop in enumerate(bounds):
        if stop > start:
            out[i] = float(np.max(vp[start:stop]))
            start = stop
    return out


def metrics_dict(metrics) -> dict:
    """StepMetrics -> JSON-safe dict (inf/nan as strings)."""
    def safe(v):
        return v if math.isfinite(v) else str(v)
    return {k: safe(float(v)) for k, v in asdict(metrics).items()}


def write_metrics(metrics_by_run: dict, path, notes_by_run: dict | None = None) -> Path:
    """metrics.json: {run: {figure: value, ..., plus the run's notes (e.g. 'signals')}}."""
    path = Path(path)
    notes_by_run = notes_by_run or {}
    path.write_text(json.dumps({n: {**metrics_dict(m), **notes_by_run.get(n, {})}
                                for n, m in metrics_by_run.items()}, indent=2) + '\n')
    return path


def nearest_angle_errors(estimates_rad, known_rad) -> np.ndarray:
    """|estimate - the nearest of the known angles| for each estimate [rad].

    For a rehearsal video of known angles held over several frames: each
    estimate is compared with the closest angle the video shows (which frame
    an estimate came from is not in the bag).
    """
    known = np.unique(np.asarray(known_rad, dtype=float))
    estimates = np.asarray(estimates_rad, dtype=float)
    if known.size == 0:
        raise ValueError('no known angles to compare with')
    return np.min(np.abs(estimates[:, None] - known[None, :]), axis=1)


def lipschitz_series(signals: RunSignals, controller_values: dict):
    """Return (time_s, running estimate) of ||A(N + dN) - A N||_Lip (eq. 15), or None.

    Uses operator_controller.robust.lipschitz_from_signals on the regulator
    pressure (plant/pressure, or on a bench the measured pressure, else what
    the driver sent: APPLIED_PRESSURES; held at each angle sample) and the
    estimated angle, with the operators of the controller's parameters: its
    nominal model and K (the `K` parameter, or scheduled as the paper loop
    does, K = k_ratio / D'(N^-1(r)), at the largest recorded reference).
    The parameter values become ControllerParameters through the node's own
    mapping (operator_controller.node_parameters.build_parameters, with the
    actuator override rule of actuator_model.overrides), so the analysis and
    the node never disagree on precedence or defaults. The operators are
    those that RAN: for the default mode (operator, A = 0)
    A(N + dN) - A N is identically 0, and so is the series (eq. 15 holds for
    every dN; their stability argument is C's, docs/controller.md). None for
    the PI baselines (no A operator) and if the values are invalid. A value
    from records is a LOWER bound of the norm (only the pairs the run
    visited): >= 1 shows eq. 15 fails, < 1 cannot show that it holds.
    """
    from operator_controller.node_parameters import build_parameters
    from operator_controller.operators import Operators, deadbeat_k_m2_per_pa
    from operator_controller.robust import lipschitz_from_signals
    values = dict(controller_values or {})
    values.pop('reference', None)   # the recorded references are used instead
    try:
        params = build_parameters(values)
    except (ValueError, OSError):
        return None
    if params.mode in ('pi', 'linearised_pi'):
        return None
    angle_topic = ANGLE_EST if signals.has(ANGLE_EST) else ANGLE_TRUE
    pressure_topic = next((t for t in APPLIED_PRESSURES if signals.has(t)), None)
    if not (signals.has(angle_topic) and pressure_topic):
        return None
    if params.mode == 'operator':   # A = 0
        t = signals.get(angle_topic)[0]
        t = t[t >= 0.0]
        return (t, np.zeros_like(t)) if t.size else None
    k = params.K
    if k == 0.0:   # scheduled
        reference = (float(np.max(signals.get(ANGLE_REF)[1])) if signals.has(ANGLE_REF)
                     else float(controller_values.get('reference', 0.0)))
        k = params.k_ratio * deadbeat_k_m2_per_pa(params.actuator, reference)
    t, y = signals.get(angle_topic)
    keep = t >= 0.0
    t, y = t[keep], y[keep]
    u = held(signals, pressure_topic, t, before=0.0)
    ok = np.isfinite(u) & np.isfinite(y)
    if np.count_nonzero(ok) < 2:
        return None
    try:
        estimate = lipschitz_from_signals(u[ok], y[ok], Operators(params.actuator, k))
    except ValueError:
        return None
    return t[ok], np.asarray(estimate.running_norm, dtype=float)


def plot_runs(runs: list, path, title: str = '', lipschitz: dict | None = None) -> Path:
    """Figs. 12-14 style: angle + reference, pressure, (Lipschitz estimate); runs overlaid."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    lipschitz = {k: v for k, v in (lipschitz or {}).items() if v is not None}
    rows = 3 if lipschitz else 2
    fig, axes = plt.subplots(rows, 1, figsize=(8, 2.6 * rows + 0.6), sharex=True)
    colours = plt.rcParams['axes.prop_cycle'].by_key()['color']
    ax_angle, ax_p = axes[0], axes[1]
    for i, run in enumerate(runs):
        c = colours[i % len(colours)]
        if run.has(ANGLE_TRUE):
            ax_angle.plot(*run.get(ANGLE_TRUE), color=c, label=f'{run.name}: true angle')
        if run.has(ANGLE_EST):
            ax_angle.plot(*run.get(ANGLE_EST), color=c, ls=':', marker='.', ms=3,
                          label=f'{run.name}: estimated (camera)')
        if run.has(PRESSURE_CMD):
            t, p = run.get(PRESSURE_CMD)
            ax_p.step(t, p / 1e3, where='post', color=c, label=f'{run.name}: command')
        if run.has(PRESSURE):
            t, p = run.get(PRESSURE)
            ax_p.plot(t, p / 1e3, color=c, ls='--', alpha=0.7, label=f'{run.name}: regulator')
        if run.has(PRESSURE_OUT):   # held between the driver's messages, like the command
            t, p = run.get(PRESSURE_OUT)
            ax_p.step(t, p / 1e3, where='post', color=c, ls='-.', alpha=0.7,
                      label=f'{run.name}: sent to the regulator')
        if run.has(PRESSURE_MEASURED):
            t, p = run.get(PRESSURE_MEASURED)
            ax_p.plot(t, p / 1e3, color=c, ls='--', alpha=0.7, label=f'{run.name}: measured')
        if run.name in lipschitz:
            axes[2].plot(*lipschitz[run.name], color=c, label=run.name)
    with_ref = [(i, r) for i, r in enumerate(runs) if r.has(ANGLE_REF)]
    t_end = max(float(run_end(x)) for x in runs)
    # One reference in black if the runs share its levels, else each run's in its colour.
    shared = len({tuple(_changes(r.get(ANGLE_REF)[1])) for _i, r in with_ref}) <= 1
    for i, run in with_ref[:1] if shared else with_ref:
        t, r = run.get(ANGLE_REF)
        ax_angle.step(np.append(t, t_end), np.append(r, r[-1]), where='post',
                      color='k' if shared else colours[i % len(colours)], lw=1,
                      ls='-' if shared else '--',
                      label='reference' if shared else f'{run.name}: reference')
    ax_angle.set_ylabel('angle [rad]')
    ax_p.set_ylabel('pressure [kPa]')
    if lipschitz:
        axes[2].axhline(1.0, color='k', lw=0.8, ls='--')
        axes[2].set_ylabel('Lipschitz estimate')
        axes[2].set_title(LIPSCHITZ_TITLE, fontsize=8)
    axes[-1].set_xlabel('time since the first reference message [s]')
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc='best')
    t_end = max(run_end(run) for run in runs)
    axes[-1].set_xlim(-0.5, t_end)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _changes(values) -> np.ndarray:
    """Return the values where they change (the levels of a reference, in order)."""
    values = np.asarray(values)
    return values[np.concatenate(([True], values[1:] != values[:-1]))] if values.size else values


def run_end(run: RunSignals) -> float:
    return max((float(t[-1]) for t, _ in run.series.values() if t.size), default=0.0)
