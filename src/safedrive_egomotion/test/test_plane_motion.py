# SPDX-License-Identifier: Apache-2.0
"""The road-plane homography and its robust fit, on exact and noisy point pairs."""
import numpy as np
import pytest

from safedrive_egomotion.plane_motion import (apply_homography, fit_plane_motion, FitSettings,
                                              horizon_row, road_homography, road_points,
                                              rot_x, rot_y, rot_z)
from safedrive_egomotion.synthetic import KITTI_K

HEIGHT = 1.65


def project(point, camera_position, yaw, pitch, roll=0.0):
    camera = KITTI_K @ rot_x(pitch) @ rot_z(roll) @ rot_y(yaw) @ (point - camera_position)
    return camera[:2] / camera[2]


def test_homography_moves_road_points_like_the_camera():
    distance, yaw, pitch, change, roll = 0.9, -0.01, 0.012, 0.002, 0.015
    chord = distance * np.array([-np.sin(yaw / 2), 0.0, np.cos(yaw / 2)])
    H = road_homography(KITTI_K, HEIGHT, distance, yaw, pitch, change, roll)
    for point in ([1.0, HEIGHT, 8.0], [-3.0, HEIGHT, 20.0], [4.0, HEIGHT, 6.5]):
        point = np.array(point)
        older = project(point, np.zeros(3), 0.0, pitch, roll)
        newer = project(point, chord, yaw, pitch + change, roll)
        np.testing.assert_allclose(apply_homography(H, older[None])[0], newer, atol=1e-9)


def test_driving_forward_moves_road_points_down_and_turning_left_moves_them_right():
    centre = KITTI_K[0, 2]
    point = np.array([[centre, 300.0]])
    ahead = apply_homography(road_homography(KITTI_K, HEIGHT, 1.0, 0.0, 0.0), point)[0]
    left = apply_homography(road_homography(KITTI_K, HEIGHT, 0.0, 0.02, 0.0), point)[0]
    assert ahead[1] > 300.0 + 5 and abs(ahead[0] - centre) < 1e-6
    assert left[0] > centre + 10


def test_road_points_and_horizon():
    assert horizon_row(KITTI_K, 0.0) == pytest.approx(KITTI_K[1, 2])
    assert horizon_row(KITTI_K, 0.01) < KITTI_K[1, 2]     # looking down: horizon rises
    row = KITTI_K[1, 2] + KITTI_K[1, 1] * HEIGHT / 10.0
    ground = road_points(KITTI_K, HEIGHT, 0.0, np.array([[KITTI_K[0, 2], row],
                                                         [100.0, 50.0]]))
    np.testing.assert_allclose(ground[0], [0.0, 10.0], atol=1e-9)
    assert np.all(np.isnan(ground[1]))                   # above the horizon


@pytest.mark.parametrize('truth', [(0.9, -0.005, 0.01, 0.001, 0.0),
                                   (0.05, 0.002, -0.01, 0.0, 0.0),
                                   (2.5, 0.01, 0.012, -0.002, -0.015),
                                   (0.9, 0.0, 0.0, 0.0, 0.02)])
def test_fit_recovers_the_motion_from_noisy_points_with_outliers(truth):
    rng = np.random.default_rng(1)
    H = road_homography(KITTI_K, HEIGHT, *truth)
    older = np.column_stack([rng.uniform(100, 1140, 300), rng.uniform(230, 370, 300)])
    newer = apply_homography(H, older) + rng.normal(0, 0.2, (300, 2))
    newer[:60] += rng.uniform(-15, 15, (60, 2))          # 20 % on moving objects
    fit = fit_plane_motion(KITTI_K, HEIGHT, older, newer, FitSettings(noise_px=0.3))
    assert fit.distance_m == pytest.approx(truth[0], abs=0.01 * truth[0] + 0.002)
    assert fit.yaw_rad == pytest.approx(truth[1], abs=2e-4)
    pitch_error = fit.pitch_rad + fit.pitch_change_rad - truth[2] - truth[3]
    if truth[0] > 0.5:
        assert np.degrees(abs(pitch_error)) < 0.1
    else:   # slow: the flow hardly depends on the pitch; the fit must say so
        assert np.degrees(np.sqrt(fit.covariance[2, 2])) > 0.1
    assert np.count_nonzero(fit.inliers[60:]) > 230 and np.count_nonzero(fit.inliers[:60]) < 20
    assert np.all(np.isfinite(fit.covariance))
