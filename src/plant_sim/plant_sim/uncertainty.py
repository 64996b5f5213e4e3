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

"""The declared uncertainty set the controller promises, and plants drawn from it (pure, no ROS).

One home for the set (docs/controller.md, "The declared uncertainty set",
gives the reason for every range). A plant of the set is the nominal rig
(Table 1, 2 kPa dead zone, plant_sim's default dynamics) with:

=====================  ====================  =================================================
dimension              range                 drawn as
=====================  ====================  =================================================
E factor               x0.6 ... x1.4         uniform in log(E)
dead zone              0 ... 4 kPa           uniform
regulator lag tau      20 ... 150 ms         uniform in log(tau)
tube delay             0 ... 30 ms           uniform
bending omega_n        15 ... 300 rad/s      uniform in log(omega_n)
bending zeta           0.4 ... 1.0           uniform
angle late             1 ... 3 samples       integer, uniform (extra, beyond the rig's)
angle noise            0.005 rad             fixed (1-sigma, Gaussian)
sample jitter          0 ... 15 ms           uniform (the amplitude; each sample draws its own)
=====================  ====================  =================================================

"The angle is d samples late" is read strictly: the angle reaches the
controller d camera periods after its frame, IN ADDITION to the rig's own
frame -> command latency (the one sample every sampled loop has: the command
computed from the frame of t_k acts until the next command,
plant_sim.closed_loop, plus the DDS latency). d = 0 is the project's rig
(nominal(); it is judged on its own at E x0.8/1.0/1.2); d = 1, 2, 3 (the
set) hand the controller at t_k the angle of t_{k-1}, t_{k-2}, t_{k-3} (a
camera with a frame of latency, an estimator that needs a frame period, a
queue): in plant_sim.closed_loop's count that is late_samples = d + 1
(PlantCase.loop_late_samples). A former reading counted the rig's own sample
as "1 late" (the set's d = 1..3 was 0..2 extra samples); docs/controller.md
gives the figures under both readings. Jitter: the command of sample k reaches
the plant after the loop's latency plus a uniform draw in [0, jitter_s]
(frame-to-command latency varies; the samples stay on the camera's clock).

Plants are drawn with FIXED seeds, one generator per plant
(numpy.random.default_rng(seed)), so plant i of a set is the same on every
machine and in every run. The TUNING set uses seeds TUNING_SEEDS, the
HELD-OUT set HELD_OUT_SEEDS; the two ranges are disjoint (a test checks
it), and nothing that tunes a controller may read HELD_OUT_SEEDS.
"""

import math
from dataclasses import asdict, dataclass

import numpy as np

from actuator_model import TABLE1
from actuator_model.rig import NOMINAL_DEAD_ZONE_PA

from .dynamics import PlantParameters

#: (low, high) of every dimension of the set (SI units; module docstring).
E_FACTOR_RANGE = (0.6, 1.4)
DEAD_ZONE_RANGE_PA = (0.0, 4000.0)
REGULATOR_LAG_RANGE_S = (0.020, 0.150)
TUBE_DELAY_RANGE_S = (0.0, 0.030)
NATURAL_FREQUENCY_RANGE_RAD_S = (15.0, 300.0)
DAMPING_RANGE = (0.4, 1.0)
LATE_SAMPLES_RANGE = (1, 3)
NOISE_STD_RAD = 0.005
JITTER_RANGE_S = (0.0, 0.015)

#: Seeds of the tuning set and of the held-out set (disjoint, see module doc).
TUNING_SEEDS = range(1000, 2000)
HELD_OUT_SEEDS = range(9000, 10000)
#: Plants in each set unless asked otherwise.
TUNING_SIZE = 24
HELD_OUT_SIZE = 24


@dataclass(frozen=True)
class PlantCase:
    """One plant of the set (SI units); `nominal()` is the project's rig."""

    e_factor: float = 1.0
    dead_zone_pa: float = NOMINAL_DEAD_ZONE_PA
    regulator_time_constant_s: float = PlantParameters.regulator_time_constant_s
    tube_delay_s: float = PlantParameters.tube_delay_s
    natural_frequency_rad_s: float = PlantParameters.natural_frequency_rad_s
    damping_ratio: float = PlantParameters.damping_ratio
    late_samples: int = 0
    noise_std_rad: float = NOISE_STD_RAD
    jitter_s: float = 0.0
    seed: int = 1

    def __post_init__(self):
        for name, value in asdict(self).items():
            if not (isinstance(value, (int, float, np.integer, np.floating))
                    and math.isfinite(value)):
                raise ValueError(f'{name} must be a finite number, got {value!r}')
        if not self.e_factor > 0.0:
            raise ValueError(f'e_factor must be > 0, got {self.e_factor!r}')
        if int(self.late_samples) != self.late_samples or self.late_samples < 0:
            raise ValueError(f'late_samples must be an integer >= 0 (extra samples beyond the '
                             f'rig\'s), got {self.late_samples!r}')
        for name in ('dead_zone_pa', 'tube_delay_s', 'noise_std_rad', 'jitter_s'):
            if getattr(self, name) < 0.0:
                raise ValueError(f'{name} must be >= 0, got {getattr(self, name)!r}')

    def plant_parameters(self) -> PlantParameters:
        """Return the simulator's parameters of this plant (the true actuator and dynamics)."""
        actuator = TABLE1.replace(youngs_modulus_pa=self.e_factor * TABLE1.youngs_modulus_pa,
                                  dead_zone_pa=float(self.dead_zone_pa))
        return PlantParameters(
            actuator=actuator, regulator_time_constant_s=float(self.regulator_time_constant_s),
            tube_delay_s=float(self.tube_delay_s),
            natural_frequency_rad_s=float(self.natural_frequency_rad_s),
            damping_ratio=float(self.damping_ratio), noise_std_rad=float(self.noise_std_rad),
            seed=int(self.seed))

    @property
    def loop_late_samples(self) -> int:
        """plant_sim.closed_loop's late_samples: the rig's own sample + the extra ones."""
        return int(self.late_samples) + 1

    def label(self) -> str:
        """Return a short human-readable description."""
        return (f'E x{self.e_factor:.2f}, dz {self.dead_zone_pa / 1e3:.1f} kPa, '
                f'lag {1e3 * self.regulator_time_constant_s:.0f} ms, '
                f'tube {1e3 * self.tube_delay_s:.0f} ms, '
                f'bend {self.natural_frequency_rad_s:.0f} rad/s z{self.damping_ratio:.2f}, '
                f'late {self.late_samples}, jitter {1e3 * self.jitter_s:.0f} ms')

    def replace(self, **changes) -> 'PlantCase':
        values = asdict(self)
        values.update(changes)
        return PlantCase(**values)


def nominal() -> PlantCase:
    """Return the project's rig: nominal E, 2 kPa, plant_sim's default dynamics, none late."""
    return PlantCase()


def _log_uniform(rng, low, high):
    return float(math.exp(rng.uniform(math.log(low), math.log(high))))


def draw_plant(seed: int) -> PlantCase:
    """Draw the plant of `seed`: every dimension from its range (module doc), fixed seed."""
    rng = np.random.default_rng(int(seed))
    return PlantCase(
        e_factor=_log_uniform(rng, *E_FACTOR_RANGE),
        dead_zone_pa=float(rng.uniform(*DEAD_ZONE_RANGE_PA)),
        regulator_time_constant_s=_log_uniform(rng, *REGULATOR_LAG_RANGE_S),
        tube_delay_s=float(rng.uniform(*TUBE_DELAY_RANGE_S)),
        natural_frequency_rad_s=_log_uniform(rng, *NATURAL_FREQUENCY_RANGE_RAD_S),
        damping_ratio=float(rng.uniform(*DAMPING_RANGE)),
        late_samples=int(rng.integers(LATE_SAMPLES_RANGE[0], LATE_SAMPLES_RANGE[1] + 1)),
        noise_std_rad=NOISE_STD_RAD,
        jitter_s=float(rng.uniform(*JITTER_RANGE_S)),
        seed=int(seed))


def _draw_set(seeds: range, size: int):
    if not 1 <= size <= len(seeds):
        raise ValueError(f'size must be in [1, {len(seeds)}], got {size!r}')
    return tuple(draw_plant(seed) for seed in seeds[:size])


def tuning_set(size: int = TUNING_SIZE):
    """Return the first `size` plants of the tuning seeds (what a controller may be tuned on)."""
    return _draw_set(TUNING_SEEDS, size)


def held_out_set(size: int = HELD_OUT_SIZE):
    """Return the first `size` plants of the held-out seeds (never used for tuning)."""
    return _draw_set(HELD_OUT_SEEDS, size)


def in_set(case: PlantCase) -> bool:
    """Whether `case` lies inside the declared set (every dimension in its range)."""
    checks = ((case.e_factor, E_FACTOR_RANGE), (case.dead_zone_pa, DEAD_ZONE_RANGE_PA),
              (case.regulator_time_constant_s, REGULATOR_LAG_RANGE_S),
              (case.tube_delay_s, TUBE_DELAY_RANGE_S),
              (case.natural_frequency_rad_s, NATURAL_FREQUENCY_RANGE_RAD_S),
              (case.damping_ratio, DAMPING_RANGE), (case.late_samples, LATE_SAMPLES_RANGE),
              (case.jitter_s, JITTER_RANGE_S))
    return all(low - 1e-12 <= value <= high + 1e-12 for value, (low, high) in checks)
