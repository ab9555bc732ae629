# SPDX-License-Identifier: Apache-2.0
"""The estimator on synthetic road images: known motion and pitch, standstill, no texture."""
import math

import numpy as np
import pytest

from safedrive_egomotion.egomotion import (camera_matrix, EgoMotionConfig, EgoMotionEstimator,
                                           REASON_FIRST_FRAME, validate_config)
from safedrive_egomotion.synthetic import KITTI_K, KITTI_SIZE, road_pair, road_texture

DT = 0.1035


@pytest.fixture(scope='module')
def texture():
    return road_texture(seed=7)


def estimate_pair(older, newer, boxes=None, config=EgoMotionConfig()):
    estimator = EgoMotionEstimator(KITTI_K, KITTI_SIZE, config)
    first = estimator.update(older, 10.0)
    assert not first.valid and first.reason == REASON_FIRST_FRAME
    return estimator.update(newer, 10.0 + DT, boxes)


@pytest.mark.parametrize('distance_m, yaw_rad, pitch_rad, change_rad', [
    (0.90, -0.005, 0.005, 0.0005),    # KITTI drive 0002: 8.7 m/s, slight right turn
    (2.50, 0.002, -0.004, -0.001),    # 24 m/s: the start-up search must find it
    (0.40, 0.010, 0.0, 0.0),          # 3.9 m/s, turning left
])
def test_speed_within_1_percent_and_pitch_within_a_tenth_of_a_degree(
        texture, distance_m, yaw_rad, pitch_rad, change_rad):
    older, newer = road_pair(distance_m, yaw_rad, pitch_rad, change_rad, texture=texture,
                             noise_std=2.0, seed=3)
    result = estimate_pair(older, newer)
    assert result.valid, result.reason
    assert not result.standstill
    speed = distance_m / DT
    assert result.speed_mps == pytest.approx(speed, rel=0.01)
    assert result.yaw_rate_radps == pytest.approx(yaw_rad / DT, abs=0.005)
    assert abs(math.degrees(result.pitch_rad - pitch_rad - change_rad)) < 0.1
    assert 0 < result.speed_std_mps < 0.05 * speed + 0.1
    assert result.inliers >= 100


def test_standstill_pair_reads_zero(texture):
    older, newer = road_pair(0.0, 0.0, 0.004, texture=texture, noise_std=2.0, seed=5)
    rng = np.random.default_rng(9)   # independent sensor noise in the second image
    newer = np.clip(newer + rng.normal(0, 2.0, newer.shape), 0, 255).astype(np.uint8)
    result = estimate_pair(older, newer)
    assert result.valid and result.standstill, result
    assert result.speed_mps == 0.0 and result.yaw_rate_radps == 0.0
    assert result.median_flow_px < 0.15


def test_slow_creep_is_not_standstill(texture):
    older, newer = road_pair(0.03, 0.0, 0.0, texture=texture, noise_std=2.0, seed=5)
    result = estimate_pair(older, newer)     # 0.29 m/s
    assert result.valid and not result.standstill, result
    assert result.speed_mps == pytest.approx(0.03 / DT, abs=0.05)


def test_textureless_pair_is_invalid_and_has_no_speed():
    rng = np.random.default_rng(2)
    older, newer = (np.clip(128 + rng.normal(0, 2.0, (375, 1242)), 0, 255).astype(np.uint8)
                    for _ in range(2))
    result = estimate_pair(older, newer)
    assert not result.valid
    assert 'texture' in result.reason
    assert math.isnan(result.speed_mps)


def test_road_covered_by_detections_is_invalid(texture):
    older, newer = road_pair(0.9, texture=texture)
    result = estimate_pair(older, newer, boxes=[(0, 150, 1242, 375)])
    assert not result.valid and 'texture' in result.reason


def test_large_gap_and_wrong_size_are_refused(texture):
    older, newer = road_pair(0.9, texture=texture)
    estimator = EgoMotionEstimator(KITTI_K, KITTI_SIZE)
    estimator.update(older, 1.0)
    gap = estimator.update(newer, 3.0)
    assert not gap.valid and 'since the previous image' in gap.reason
    with pytest.raises(ValueError, match='1242x375'):
        estimator.update(np.zeros((100, 200), np.uint8), 3.1)
    with pytest.raises(ValueError, match='uint8'):
        estimator.update(np.zeros((375, 1242), np.float32), 3.2)


def test_rgb_and_grey_give_the_same_estimate(texture):
    older, newer = road_pair(0.9, texture=texture, noise_std=2.0)
    grey = estimate_pair(older, newer)
    rgb = estimate_pair(*(np.repeat(image[..., None], 3, axis=2) for image in (older, newer)))
    assert rgb.speed_mps == pytest.approx(grey.speed_mps, rel=1e-3)


def test_bad_configuration_and_camera_are_named():
    with pytest.raises(ValueError, match='camera_height_m'):
        validate_config(EgoMotionConfig(camera_height_m=0.0))
    with pytest.raises(ValueError, match='downscale_levels'):
        validate_config(EgoMotionConfig(downscale_levels=5))
    with pytest.raises(ValueError, match='3x4'):
        camera_matrix(np.zeros((3, 3)))
    with pytest.raises(ValueError, match='upper-triangular'):
        camera_matrix(np.zeros((3, 4)))
    P = np.hstack([KITTI_K, [[44.857], [0.216], [0.0027]]])
    np.testing.assert_allclose(camera_matrix(P), KITTI_K)
