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

"""CameraRenderer: marker centroids on the analytic arc, geometry convention, defects, seeds."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from actuator_model import TABLE1
from plant_sim.camera import CameraParameters, CameraRenderer, arc_points_px

LENGTH_M = TABLE1.length_m
ANGLES = [-5.7, -4.0, -2.5, -1.0, -0.2, 0.0, 0.3, 1.0, 2.0, 3.0, 4.5, 5.7]


def colour_centroid(image, channel, threshold=60):
    """Centroid (x, y) of pixels where `channel` exceeds both others by `threshold`."""
    img = image.astype(int)
    others = [c for c in range(3) if c != channel]
    mask = img[:, :, channel] - np.maximum(img[:, :, others[0]], img[:, :, others[1]]) > threshold
    ys, xs = np.nonzero(mask)
    assert xs.size > 50, 'marker not found'
    return xs.mean(), ys.mean()


@pytest.fixture(scope='module')
def renderer():
    return CameraRenderer(CameraParameters(), LENGTH_M)


@pytest.mark.parametrize('angle', ANGLES)
def test_plant_camera_marker_centroids_match_analytic_arc(renderer, angle):
    frame = renderer.render(angle)
    assert frame.image.shape == (480, 640, 3) and frame.image.dtype == np.uint8
    assert not frame.dropped
    expected_tip = arc_points_px(angle, renderer.length_px, (320.0, 370.0), -math.pi / 2)[-1]
    assert_allclose(frame.tip_px, expected_tip, atol=1e-9)
    assert_allclose(colour_centroid(frame.image, 0), frame.tip_px, atol=0.5)
    assert_allclose(colour_centroid(frame.image, 2), frame.root_px, atol=0.5)


@pytest.mark.parametrize('angle', [-3.0, 1.5, 5.0])
def test_plant_camera_bgr8_swaps_channels_and_blur_keeps_centroid(angle):
    params = CameraParameters(encoding='bgr8', blur_sigma_px=1.0)
    frame = CameraRenderer(params, LENGTH_M).render(angle)
    assert_allclose(colour_centroid(frame.image, 2, threshold=40), frame.tip_px, atol=0.5)
    assert_allclose(colour_centroid(frame.image, 0, threshold=40), frame.root_px, atol=0.5)


def test_plant_camera_geometry_convention_chord_is_half_the_angle():
    rng = np.random.default_rng(0)
    for beta in (-math.pi / 2, 0.3, 2.0):
        for angle in rng.uniform(-6.2, 6.2, 20):
            points = arc_points_px(angle, 250.0, (300.0, 200.0), beta, count=200)
            a = np.array([math.cos(beta), math.sin(beta)])
            b = np.array([-math.sin(beta), math.cos(beta)])
            chord = points[-1] - points[0]
            assert_allclose(2 * math.atan2(chord @ b, chord @ a), angle, atol=1e-9)
            # constant curvature: the polyline length is L
            length = np.sum(np.hypot(*np.diff(points, axis=0).T))
            assert_allclose(length, 250.0, rtol=1e-4)
    # default axis points up, positive angles bend right
    tip = arc_points_px(0.5, 250.0, (320.0, 370.0), -math.pi / 2)[-1]
    assert tip[0] > 320.0 and tip[1] < 370.0
    assert_allclose(arc_points_px(0.0, 250.0, (320.0, 370.0), -math.pi / 2)[-1], (320, 120))


@pytest.mark.parametrize('angle', [-5.7, -math.pi, 4.5, 5.7])
def test_plant_camera_large_bends_stay_in_the_image_and_markers_apart(renderer, angle):
    frame = renderer.render(angle)
    r = renderer.params.marker_radius_px
    for x, y in (frame.tip_px, frame.root_px):
        assert r <= x <= 640 - r and r <= y <= 480 - r
    assert math.dist(frame.tip_px, frame.root_px) > 2 * r + 2
    points = arc_points_px(angle, renderer.length_px, (320.0, 370.0), -math.pi / 2)
    assert points[:, 0].min() > 0 and points[:, 1].max() < 480


def test_plant_camera_body_and_background_are_neither_red_nor_blue(renderer):
    image = renderer.render(0.0).image.astype(int)
    for channel in (0, 2):
        others = [c for c in range(3) if c != channel]
        mask = image[:, :, channel] - np.maximum(image[:, :, others[0]],
                                                 image[:, :, others[1]]) > 60
        ys, xs = np.nonzero(mask)
        # only pixels within the marker discs
        centre = (320, 120) if channel == 0 else (320, 370)
        assert np.all(np.hypot(xs - centre[0], ys - centre[1]) < 7.5)


def test_plant_camera_same_seed_same_noisy_frames_and_reset_repeats():
    params = CameraParameters(noise_std=5.0, drop_probability=0.3, seed=7)
    a, b = CameraRenderer(params, LENGTH_M), CameraRenderer(params, LENGTH_M)
    frames_a = [a.render(0.1 * k) for k in range(10)]
    frames_b = [b.render(0.1 * k) for k in range(10)]
    assert [f.dropped for f in frames_a] == [f.dropped for f in frames_b]
    for fa, fb in zip(frames_a, frames_b):
        if not fa.dropped:
            assert np.array_equal(fa.image, fb.image)
    a.reset()
    assert [a.render(0.1 * k).dropped for k in range(10)] == [f.dropped for f in frames_a]
    other = CameraRenderer(params.replace(seed=8, drop_probability=0.0), LENGTH_M).render(0.0)
    first = next(f for f in frames_a if not f.dropped)
    assert not np.array_equal(other.image, first.image)


def test_plant_camera_noise_has_the_requested_spread():
    clean = CameraRenderer(CameraParameters(), LENGTH_M).render(0.0).image.astype(float)
    noisy = CameraRenderer(CameraParameters(noise_std=4.0), LENGTH_M).render(0.0).image
    diff = noisy.astype(float) - clean
    assert_allclose(diff[:100].std(), 4.0, rtol=0.05)
    assert abs(diff[:100].mean()) < 0.2


def test_plant_camera_dropped_frames_have_no_image_and_true_markers():
    renderer = CameraRenderer(CameraParameters(drop_probability=1.0), LENGTH_M)
    frame = renderer.render(1.0)
    assert frame.dropped and frame.image is None
    assert_allclose(frame.tip_px, CameraRenderer(CameraParameters(), LENGTH_M).render(1.0).tip_px)
    half = CameraRenderer(CameraParameters(drop_probability=0.5, seed=1), LENGTH_M)
    drops = sum(half.render(0.0).dropped for _ in range(400))
    assert 150 < drops < 250


def test_plant_camera_illumination_gradient_brightens_one_side():
    image = CameraRenderer(CameraParameters(illumination_gradient=0.4), LENGTH_M).render(0.0).image
    left, right = image[:, :20].mean(), image[:, -20:].mean()
    nominal = np.mean(CameraParameters().background_rgb)
    assert_allclose(left / nominal, 0.81, atol=0.02)
    assert_allclose(right / nominal, 1.19, atol=0.02)


@pytest.mark.parametrize('field, value', [('width_px', 4), ('noise_std', -1.0),
                                          ('encoding', 'mono8'), ('drop_probability', 1.5),
                                          ('base_px', (1.0, math.nan)), ('tip_rgb', (300, 0, 0))])
def test_plant_camera_bad_parameters_raise_naming_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        CameraParameters(**{field: value})


def test_plant_camera_rejects_non_finite_angle(renderer):
    with pytest.raises(ValueError, match='angle_rad'):
        renderer.render(math.nan)


@pytest.mark.parametrize('params', [
    CameraParameters(),
    CameraParameters(encoding='bgr8', blur_sigma_px=1.0, illumination_gradient=0.4),
    CameraParameters(noise_std=3.0, drop_probability=0.3, seed=5),
    CameraParameters(width_px=97, height_px=61, scale_px_per_m=4000.0, base_px=(48.0, 50.0)),
])
def test_plant_camera_render_into_a_reused_buffer_gives_the_same_frames(params):
    fresh, reused = CameraRenderer(params, LENGTH_M), CameraRenderer(params, LENGTH_M)
    # Rows padded by 5 bytes, as a message with step > width * 3 would have them.
    h, w = params.height_px, params.width_px
    backing = np.full((h, w * 3 + 5), 77, dtype=np.uint8)
    padded = backing[:, :w * 3].reshape(h, w, 3)
    assert padded.strides[0] == w * 3 + 5
    plain = np.zeros((h, w, 3), dtype=np.uint8)
    for out in (plain, padded):
        fresh.reset(), reused.reset()
        for angle in (0.0, 1.2, 1.25, -3.0, 5.7, 0.4, 0.4, -0.1):
            expected, got = fresh.render(angle), reused.render_into(angle, out)
            assert got.dropped == expected.dropped and got.tip_px == expected.tip_px
            if not got.dropped:
                assert got.image is out
                assert np.array_equal(out, expected.image)
    assert np.all(backing[:, w * 3:] == 77)  # the padding is not written


def test_plant_camera_render_into_refuses_a_wrong_buffer_and_forget_rewrites_all(renderer):
    with pytest.raises(ValueError, match='out must be'):
        renderer.render_into(0.0, np.zeros((480, 640, 4), np.uint8))
    with pytest.raises(ValueError, match='out must be'):
        renderer.render_into(0.0, np.zeros((480, 640, 3), np.float32))
    out = np.zeros((480, 640, 3), np.uint8)
    renderer.render_into(1.0, out)
    out[:5] = 0  # written by someone else
    renderer.forget_buffer()
    assert np.array_equal(renderer.render_into(1.0, out).image, renderer.render(1.0).image)


def test_plant_camera_scalar_arc_equals_the_closed_form_near_and_far_from_straight():
    """arc_points_px (math, sample by sample) agrees with the closed form of p(s).

    p(s) = base + a s sinc(x) + b s (x/2) sinc(x/2)^2, x = theta s / L (numpy's sinc is
    finite at 0), also for |theta| < 1e-6.
    """
    base, length = (320.0, 370.0), 250.0
    s = np.linspace(0.0, length, 48)
    for beta in (-math.pi / 2, 0.3):
        a = np.array([math.cos(beta), math.sin(beta)])
        b = np.array([-math.sin(beta), math.cos(beta)])
        for angle in (0.0, 1e-9, -1e-7, 5e-6, 1e-3, -0.4, 2.0, -6.2, 6.2):
            x = angle * s / length
            along = s * np.sinc(x / math.pi)
            lateral = s * (x / 2.0) * np.sinc(x / (2.0 * math.pi)) ** 2
            expected = np.asarray(base) + along[:, None] * a + lateral[:, None] * b
            assert_allclose(arc_points_px(angle, length, base, beta), expected, atol=1e-9,
                            err_msg=f'angle {angle}, beta {beta}')
