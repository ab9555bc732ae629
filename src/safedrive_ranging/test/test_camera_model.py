# SPDX-License-Identifier: Apache-2.0
"""The camera model against the real KITTI P_rect_02 and against hand-derived geometry."""
import numpy as np
import pytest

from safedrive_common.kitti import read_raw_camera_calibration
from safedrive_ranging.camera_model import (CameraModel, CameraModelError, CameraMount,
                                            validate_projection)

SIMPLE_P = np.array([[700.0, 0.0, 600.0, 0.0], [0.0, 700.0, 180.0, 0.0], [0.0, 0.0, 1.0, 0.0]])


@pytest.fixture(scope='module')
def kitti_camera(kitti_dir):
    calib = read_raw_camera_calibration(kitti_dir / 'raw' / '2011_09_26' / 'calib_cam_to_cam.txt')
    return CameraModel(calib.P_rect, CameraMount(), (calib.width, calib.height))


def test_kitti_ground_points_land_on_the_known_pixels(kitti_camera):
    # 10 m and 20 m ahead of the reference camera (cam 0, the frame of the KITTI labels),
    # on the road 1.65 m below it.
    road = kitti_camera.reference_to_vehicle([[0.0, 1.65, 10.0], [0.0, 1.65, 20.0]])
    np.testing.assert_allclose(road[:, 2], 0.0, atol=0.001)  # cam 2 is as high as cam 0
    pixels = kitti_camera.road_to_pixel(road[:, :2])
    np.testing.assert_allclose(pixels[0], [613.9, 291.9], atol=0.1)
    np.testing.assert_allclose(pixels[1], [611.7, 232.4], atol=0.1)
    # In the vehicle frame: 10 m ahead of cam 0 is 10 m - 1.65 m ahead of the bumper, and
    # 6 cm right of the centre line, where cam 2 (the camera, on the centre line) is not.
    np.testing.assert_allclose(road[0, :2], [10.0 - 1.65 + 0.0027, -0.0598], atol=0.001)


def test_kitti_pixels_map_back_to_the_road_within_a_centimetre(kitti_camera):
    road = np.array([[8.2, 0.0], [18.2, 0.0], [4.0, 3.5], [30.0, -7.0], [55.0, 12.0]])
    back = kitti_camera.pixel_to_road(kitti_camera.road_to_pixel(road))
    np.testing.assert_allclose(back, road, atol=0.01)


def test_kitti_camera_2_sits_left_of_the_reference_camera(kitti_camera):
    # P_rect_02's translation column: cam 2 is ~6 cm left of cam 0, at the same height.
    np.testing.assert_allclose(kitti_camera.center_vehicle, [-1.65, 0.0, 1.65], atol=1e-12)
    cam0 = kitti_camera.reference_to_vehicle([[0.0, 0.0, 0.0]])[0]
    assert -0.065 < cam0[1] < -0.055
    assert cam0[2] == pytest.approx(1.65, abs=0.001)


def test_horizon_of_a_level_camera_is_the_principal_row(kitti_camera):
    assert kitti_camera.horizon_row(100.0) == pytest.approx(172.854, abs=1e-6)
    assert np.isnan(kitti_camera.road_depth([[600.0, 172.0]])[0])
    assert kitti_camera.road_depth([[600.0, 174.0]])[0] > 100


def test_pitch_moves_rows_as_the_angles_say():
    height, pitch = 1.5, 0.03
    camera = CameraModel(SIMPLE_P, CameraMount(camera_height_m=height, camera_to_bumper_m=0.0,
                                               pitch_rad=pitch))
    for distance in (5.0, 12.0, 40.0):
        row = camera.road_to_pixel([[distance, 0.0]])[0, 1]
        expected = 180.0 + 700.0 * np.tan(np.arctan(height / distance) - pitch)
        assert row == pytest.approx(expected, abs=1e-6)
    assert camera.horizon_row(600.0) == pytest.approx(180.0 - 700.0 * np.tan(pitch))
    road = np.array([[6.0, 1.0], [25.0, -3.0]])
    np.testing.assert_allclose(camera.pixel_to_road(camera.road_to_pixel(road)), road,
                               atol=1e-9)


def test_roll_tilts_the_horizon_and_still_round_trips():
    roll = 0.02
    camera = CameraModel(SIMPLE_P, CameraMount(roll_rad=roll))
    slope = (camera.horizon_row(1000.0) - camera.horizon_row(200.0)) / 800.0
    assert abs(slope) == pytest.approx(np.tan(roll), rel=1e-6)
    road = np.array([[10.0, 2.0], [35.0, -4.0]])
    np.testing.assert_allclose(camera.pixel_to_road(camera.road_to_pixel(road)), road,
                               atol=1e-9)


def test_mounting_offsets_move_the_vehicle_frame():
    mount = CameraMount(camera_height_m=1.2, camera_to_bumper_m=2.0,
                        camera_lateral_offset_m=0.4)
    camera = CameraModel(SIMPLE_P, mount)
    # Road point 10 m ahead of the bumper, 1 m left of the centre line: in the camera
    # frame 12 m ahead, 0.6 m left (x = -0.6), 1.2 m down.
    point_ref = camera.vehicle_to_reference([[10.0, 1.0, 0.0]])[0]
    np.testing.assert_allclose(point_ref, [-0.6, 1.2, 12.0], atol=1e-12)
    np.testing.assert_allclose(camera.center_vehicle, [-2.0, 0.4, 1.2], atol=1e-12)


@pytest.mark.parametrize('P, reason', [
    (np.zeros(12), 'focal'),
    (np.full(12, np.nan), 'NaN'),
    (np.ones(9), 'expected 12'),
    (np.array([[700.0, 0, 600, 0], [0, 700, 180, 0], [0.1, 0, 1, 0]]), 'rectified'),
])
def test_unusable_projections_are_rejected_with_the_reason(P, reason):
    with pytest.raises(CameraModelError, match=reason):
        validate_projection(P)


def test_non_positive_camera_height_is_rejected():
    with pytest.raises(CameraModelError, match='camera_height_m'):
        CameraModel(SIMPLE_P, CameraMount(camera_height_m=0.0))
