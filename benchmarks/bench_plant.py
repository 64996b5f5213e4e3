"""plant_sim: camera frames/s at 640x480 and the simulator's real-time factor at a 1 ms step."""


import warnings

import numpy as np
from benchlib import median_time_s

from actuator_model import TABLE1, pressure_from_angle
from plant_sim.camera import CameraParameters, CameraRenderer
from plant_sim.dynamics import PlantParameters, PlantSimulator


def _render_rate(params, angles):
    renderer = CameraRenderer(params, TABLE1.length_m)
    index = [0]

    def one():
        renderer.render(angles[index[0] % angles.size])
        index[0] += 1
    return 1.0 / median_time_s(one, repeat=7, number=60)


def run(report):
    angles = np.linspace(-5.7, 5.7, 97)
    clean = CameraParameters()
    frame = CameraRenderer(clean, TABLE1.length_m).render(1.0).image
    copy_rate = 1.0 / median_time_s(lambda: np.copy(frame), repeat=7, number=60)
    for label, params in (
            ('clean', clean),
            ('noise 3 + blur 1 px + illumination 0.4',
             clean.replace(noise_std=3.0, blur_sigma_px=1.0, illumination_gradient=0.4))):
        rate = _render_rate(params, angles)
        report.add('plant_sim', f'render 640x480, {label}', rate, 'frames/s',
                   baseline='np.copy of one 640x480x3 frame', baseline_value=copy_rate,
                   target='>= 200 frames/s', met=rate >= 200.0,
                   note='ratio = render rate / copy rate (a copy is the floor of any render).')

    plant = PlantSimulator(PlantParameters(actuator=TABLE1.replace(dead_zone_pa=2000.0)))
    simulated_s = 20.0

    def simulate():
        plant.reset()
        plant.set_command(pressure_from_angle(3.0, plant.params.actuator))
        plant.advance(simulated_s / 2)
        plant.set_command(30e3)  # above p_crit: the saturated branch too
        plant.advance(simulated_s / 2)
    with warnings.catch_warnings():
        warnings.simplefilter('ignore')
        wall_s = median_time_s(simulate, repeat=5)
    steps = simulated_s / plant.params.internal_step_s
    factor = simulated_s / wall_s
    report.add('plant_sim', 'dynamics real-time factor, 1 ms step', factor, 'x real time',
               baseline='real time (1 s simulated per 1 s wall)', baseline_value=1.0,
               target='>= 100x', met=factor >= 100.0,
               note=f'{steps / wall_s / 1e6:.2f} M internal steps/s; 20 s simulated per run '
                    f'(regulator lag + tube delay + eq. (10) + 2nd-order bending).')
