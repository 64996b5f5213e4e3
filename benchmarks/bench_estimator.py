"""angle_estimator: frames/s at 640x480 on one core per method, and accuracy on renders.

Speed is measured on a sweep of plant_sim frames (noise, blur, uneven light)
as the node sees them, one after the other, so the default method's
tracking windows work as in use. Baseline: a bare pass over the frame's
bytes (np.sum, and frame.copy()) in the same run.
"""

import math

import cv2
import numpy as np
from benchlib import median_time_s

from actuator_model import TABLE1
from angle_estimator.estimator import AngleEstimator, EstimatorParameters
from angle_estimator.image_conversion import image_view
from plant_sim.camera import CameraParameters, CameraRenderer

LOOKS = dict(noise_std=5.0, blur_sigma_px=1.0, illumination_gradient=0.5,
             illumination_angle_rad=0.5)
CONDITIONS = {
    'clean': dict(),
    'noise 5, blur 1 px, light +-25 %': LOOKS,
    'noise 8, blur 1.5 px, light +-30 %': dict(noise_std=8.0, blur_sigma_px=1.5,
                                               illumination_gradient=0.6,
                                               illumination_angle_rad=2.0),
}
VARIANTS = {
    'hsv (default: tracking windows, coarse step 4)': dict(),
    'hsv without tracking (coarse search every frame)': dict(track=False),
    'hsv full resolution (coarse_step 1, no tracking)': dict(track=False, coarse_step=1),
    'paper (six steps of §3.1, whole frame)': dict(method='paper'),
}


def accuracy_table(seeds=range(5)):
    """{condition: {method: max |error| [rad]}} over -5.5..5.5 rad in 0.25 rad steps."""
    angles = np.round(np.arange(-5.5, 5.51, 0.25), 2)
    table = {}
    for name, looks in CONDITIONS.items():
        table[name] = {}
        for method in ('hsv', 'paper'):
            worst, squares = 0.0, []
            for seed in seeds:
                renderer = CameraRenderer(CameraParameters(seed=seed, **looks), TABLE1.length_m)
                est = AngleEstimator(EstimatorParameters(method=method))
                errors = np.array([est.estimate(renderer.render(float(a)).image).angle_rad - a
                                   for a in angles])
                worst = max(worst, float(np.max(np.abs(errors))))
                squares.extend(errors ** 2)
            table[name][method] = (worst, float(np.sqrt(np.mean(squares))))
    return table


def run(report):
    cv2.setNumThreads(1)
    renderer = CameraRenderer(CameraParameters(**LOOKS), TABLE1.length_m)
    sweep = 5.5 * np.sin(np.linspace(0.0, 2 * math.pi, 100, endpoint=False))  # <= 0.35 rad/frame
    frames = [renderer.render(float(a)).image for a in sweep]
    frame = frames[0]
    sum_s = median_time_s(lambda: frame.sum(dtype=np.uint64), repeat=15, number=20)
    copy_s = median_time_s(frame.copy, repeat=15, number=50)
    section = 'angle_estimator speed (640x480, one core)'
    for name, changes in VARIANTS.items():
        est = AngleEstimator(EstimatorParameters(**changes))

        def all_frames():
            for image in frames:
                est.estimate(image)
        per_frame_s = median_time_s(all_frames, repeat=5) / len(frames)
        is_default = not changes
        report.add(section, f'{name}: frames/s', 1.0 / per_frame_s, 'frames/s',
                   baseline='np.sum over the frame bytes, passes/s',
                   baseline_value=1.0 / sum_s,
                   target='>= 1000 frames/s' if is_default else '',
                   met=(1.0 / per_frame_s >= 1000.0) if is_default else None,
                   note=f'{per_frame_s * 1e6:.0f} us/frame; ratio > 1: faster than one '
                        f'np.sum pass over the frame')
    report.add(section, 'frame.copy(): passes/s', 1.0 / copy_s, 'passes/s',
               baseline='np.sum over the frame bytes, passes/s', baseline_value=1.0 / sum_s,
               note='the cheapest pass over the 921,600 bytes (memcpy)')
    data = frame.tobytes()
    est = AngleEstimator()

    def from_message():
        est.estimate_view(image_view(480, 640, 'rgb8', 640 * 3, 0, data))
    message_s = median_time_s(from_message, repeat=7, number=50)
    view_s = median_time_s(lambda: image_view(480, 640, 'rgb8', 640 * 3, 0, data),
                           repeat=7, number=200)
    report.add(section, 'image_view of message bytes (zero copy)', view_s * 1e6, 'us',
               baseline='frame.copy()', baseline_value=copy_s * 1e6,
               note='ratio < 1: the conversion costs less than copying the frame once')
    report.add(section, 'message bytes -> angle, same frame repeated (hsv default)',
               1.0 / message_s, 'frames/s', baseline='np.sum over the frame bytes, passes/s',
               baseline_value=1.0 / sum_s, note='tracking window hits on every frame')

    table = accuracy_table()
    for condition, by_method in table.items():
        hsv_max, hsv_rms = by_method['hsv']
        paper_max, paper_rms = by_method['paper']
        report.add('angle_estimator accuracy (plant_sim renders, -5.5..5.5 rad, 5 seeds)',
                   f'{condition}: hsv max abs error', hsv_max, 'rad',
                   baseline='paper method max abs error, same images', baseline_value=paper_max,
                   target='<= 0.02 rad', met=hsv_max <= 0.02,
                   note=f'rms hsv {hsv_rms:.4f} rad, paper {paper_rms:.4f} rad')
