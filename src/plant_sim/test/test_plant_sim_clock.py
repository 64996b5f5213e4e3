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

"""SimulationPacer: fixed clock steps, exact frame times, time between ticks, lag."""

import pytest

from plant_sim.sim_clock import SimulationPacer


def run(pacer, ticks):
    """(time, frame due by then) of each tick, as the node asks."""
    out = []
    for _ in range(ticks):
        t = pacer.tick()
        out.append((t, pacer.due_frame(t)))
    return out


@pytest.mark.parametrize('clock_hz, camera_hz, rtf', [(100.0, 10.0, 1.0), (1000.0, 30.0, 2.0),
                                                      (250.0, 7.0, 0.5)])
def test_plant_sim_clock_steps_and_exact_frame_times(clock_hz, camera_hz, rtf):
    pacer = SimulationPacer(clock_hz, camera_hz, rtf)
    ticks = run(pacer, int(3 * clock_hz))
    step = round(1e9 / clock_hz)
    assert [t for t, _ in ticks] == [step * (k + 1) for k in range(len(ticks))]
    frames = [f for _, f in ticks if f is not None]
    period = round(1e9 / camera_hz)
    assert frames == [period * (k + 1) for k in range(len(frames))]
    assert len(frames) == 3_000_000_000 // period
    for t, f in ticks:  # each frame lies within the step that reports it
        if f is not None:
            assert t - step < f <= t
    assert pacer.step_s == pytest.approx(1 / clock_hz)
    assert pacer.wall_period_s == pytest.approx(1 / clock_hz / rtf)


def test_plant_sim_clock_a_frame_is_due_once_even_when_asked_between_ticks():
    pacer = SimulationPacer(100.0, 10.0)
    for _ in range(9):
        pacer.tick()
    assert pacer.due_frame(95_000_000) is None
    assert pacer.due_frame(100_000_000) == 100_000_000  # asked by a command mid-step
    assert pacer.tick() == 100_000_000 and pacer.due_frame(100_000_000) is None


def test_plant_sim_clock_frames_faster_than_the_clock_show_the_latest():
    pacer = SimulationPacer(10.0, 25.0)
    assert [f for _, f in run(pacer, 4)] == [80_000_000, 200_000_000, 280_000_000, 400_000_000]


def test_plant_sim_clock_camera_rate_change_keeps_the_phase_of_the_last_frame():
    pacer = SimulationPacer(100.0, 10.0)
    run(pacer, 25)  # frames at 0.1, 0.2; now 0.25 (too late for one at 0.25)
    pacer.set_camera_rate(20.0)
    frames = [f for _, f in run(pacer, 20) if f is not None]
    assert frames[:3] == [300_000_000, 350_000_000, 400_000_000]


def test_plant_sim_clock_time_flows_between_ticks_at_most_one_step():
    pacer = SimulationPacer(100.0, 10.0, real_time_factor=2.0)
    assert pacer.now_ns(5.0) == 0  # before the first tick: time 0
    pacer.tick(10.0)
    assert pacer.now_ns(10.0) == 10_000_000
    assert pacer.now_ns(10.003) == 16_000_000  # 3 ms wall x 2
    assert pacer.now_ns(10.5) == 20_000_000  # never past the next tick's time
    assert pacer.now_ns(9.0) == 10_000_000  # never before the last tick
    pacer.tick(10.5)
    assert pacer.now_ns(10.501) == 22_000_000


def test_plant_sim_clock_lag_counts_only_time_behind_the_wall():
    pacer = SimulationPacer(100.0, 10.0, real_time_factor=2.0)
    run(pacer, 100)  # 1 s of simulation
    assert pacer.lag_s(0.5) == pytest.approx(0.0)
    assert pacer.lag_s(0.4) == 0.0  # ahead is not lag
    assert pacer.lag_s(0.75) == pytest.approx(0.5)


@pytest.mark.parametrize('kwargs', [{'clock_rate_hz': 0.0}, {'camera_rate_hz': -1.0},
                                    {'real_time_factor': 0.0},
                                    {'real_time_factor': float('inf')}])
def test_plant_sim_clock_refuses_bad_rates(kwargs):
    args = {'clock_rate_hz': 100.0, 'camera_rate_hz': 10.0, 'real_time_factor': 1.0, **kwargs}
    with pytest.raises(ValueError, match=next(iter(kwargs))):
        SimulationPacer(**args)


def test_plant_sim_clock_follower_catches_up_and_skips_beyond_the_bound():
    from plant_sim.sim_clock import ClockFollower
    follower = ClockFollower(start_s=100.0, max_catch_up_s=5.0)
    assert follower.advance_s(100.1, 0.0) == pytest.approx(0.1)
    assert follower.advance_s(99.0, 0.1) == 0.0  # a clock that went back: nothing to do
    assert follower.lag_s(100.5, 0.1) == pytest.approx(0.4)
    # A 30 s stall: 5 s of catching up, 24.9 s skipped for good.
    assert follower.advance_s(130.1, 0.1) == pytest.approx(5.0)
    assert follower.skipped_s == pytest.approx(25.0)
    assert follower.advance_s(130.2, 5.1) == pytest.approx(0.1)
    assert follower.lag_s(130.2, 5.2) == pytest.approx(0.0)


def test_plant_sim_clock_follower_without_a_clock_yet_starts_at_the_first_time_it_sees():
    from plant_sim.sim_clock import ClockFollower
    follower = ClockFollower(start_s=0.0)  # use_sim_time before the first /clock
    assert follower.advance_s(0.0, 0.0) == 0.0 and follower.lag_s(0.0, 0.0) == 0.0
    assert follower.advance_s(1000.0, 0.0) == 0.0  # a bag's clock at 1000 s: no catching up
    assert follower.skipped_s == 0.0
    assert follower.advance_s(1000.25, 0.0) == pytest.approx(0.25)
