# SPDX-License-Identifier: Apache-2.0
"""Ranging of boxes synthesised from known 3D objects with the real KITTI camera."""
import numpy as np
import pytest

from safedrive_common.kitti import read_raw_camera_calibration
from safedrive_msgs.msg import RangedObject
from safedrive_ranging.camera_model import CameraModel, CameraMount
from safedrive_ranging.ranging import (CLASS_PRIORS, near_face_lateral, range_boxes,
                                       RangingConfig, STATUS_ABOVE_HORIZON,
                                       STATUS_BEYOND_MAX_RANGE, STATUS_CUT_OFF_BOTTOM,
                                       STATUS_INVALID_BOX, STATUS_OK,
                                       STATUS_TRUNCATED_SIDE)

CAR = CLASS_PRIORS['Car']
ROAD_PLANE = RangingConfig(method='road_plane')
FUSED = RangingConfig(method='fused')


@pytest.fixture(scope='module')
def camera(kitti_dir):
    calib = read_raw_camera_calibration(kitti_dir / 'raw' / '2011_09_26' / 'calib_cam_to_cam.txt')
    return CameraModel(calib.P_rect, CameraMount(), (calib.width, calib.height))


def object_box(camera, near_x, center_y, length, width, height, road_z=0.0):
    """Image box of a road-aligned 3D box whose near face is at vehicle x = near_x."""
    xs = (near_x, near_x + length)
    ys = (center_y - width / 2, center_y + width / 2)
    zs = (road_z, road_z + height)
    corners = np.array([[x, y, z] for x in xs for y in ys for z in zs])
    pixels = camera.project_vehicle(corners)
    return [*pixels.min(axis=0), *pixels.max(axis=0)]


@pytest.mark.parametrize('method', [ROAD_PLANE, FUSED])
@pytest.mark.parametrize('near_x, center_y', [(15.0, 0.3), (8.0, -0.5), (25.0, 6.0),
                                              (40.0, -9.0)])
def test_a_board_of_typical_car_size_comes_back_within_a_centimetre(
        camera, method, near_x, center_y):
    # A thin board (no visible side) of the class's typical height and width: both depth
    # cues are exact, so any error is in the geometry.
    box = object_box(camera, near_x, center_y, 0.001, CAR.width_m, CAR.height_m)
    result = range_boxes(camera, [box], ['Car'], method)
    assert result.status[0] == STATUS_OK
    assert result.longitudinal_m[0] == pytest.approx(near_x, abs=0.01)
    assert result.lateral_m[0] == pytest.approx(center_y, abs=0.01)


@pytest.mark.parametrize('near_x, center_y', [(15.0, 0.3), (25.0, 6.0), (30.0, -12.0)])
def test_a_car_with_visible_side_gets_its_near_face_centre(camera, near_x, center_y):
    box = object_box(camera, near_x, center_y, 4.0, CAR.width_m, 1.5)
    result = range_boxes(camera, [box], ['Car'], ROAD_PLANE)
    assert result.longitudinal_m[0] == pytest.approx(near_x, abs=0.01)
    assert result.lateral_m[0] == pytest.approx(center_y, abs=0.01)
    # The paper's midpoint of the two bottom corners is pulled toward the visible side.
    midpoint = (result.left_ground_m[0, 1] + result.right_ground_m[0, 1]) / 2
    if abs(center_y) > 3:
        assert abs(midpoint - center_y) > 0.2


def test_fused_ranging_survives_a_road_that_is_not_flat(camera):
    # The road 40 m ahead is 0.6 m higher than the plane under the camera (a rise).
    truth = 40.0
    box = object_box(camera, truth, 1.0, 0.001, CAR.width_m, CAR.height_m, road_z=0.6)
    flat = range_boxes(camera, [box], ['Car'], ROAD_PLANE).longitudinal_m[0]
    fused = range_boxes(camera, [box], ['Car'], FUSED).longitudinal_m[0]
    assert abs(flat - truth) > 10.0
    assert abs(fused - truth) < 1.5


def test_unknown_class_gets_a_generic_prior_and_a_wide_sigma(camera):
    box = object_box(camera, 20.0, 0.0, 0.001, 1.6, 1.5)
    unknown = range_boxes(camera, [box], ['Spaceship'], FUSED)
    car = range_boxes(camera, [box], ['Car'], FUSED)
    assert unknown.unknown_classes == ('Spaceship',) and car.unknown_classes == ()
    assert unknown.status[0] == STATUS_OK
    assert unknown.longitudinal_m[0] == pytest.approx(20.0, rel=0.2)
    assert unknown.longitudinal_std_m[0] > car.longitudinal_std_m[0]


def test_every_box_of_a_frame_gets_its_own_status(camera):
    ok = object_box(camera, 20.0, 0.0, 4.0, 1.6, 1.5)
    above_horizon = [500.0, 100.0, 560.0, 160.0]        # horizon is row 172.9
    nan_box = [np.nan, 200.0, 300.0, 250.0]
    inverted = [400.0, 250.0, 350.0, 200.0]           # x2 < x1, y2 < y1
    near = object_box(camera, 2.0, 0.0, 4.0, 1.6, 1.5)  # its bottom is below the image
    cut_off = [near[0], near[1], near[2], 374.0]
    far = object_box(camera, 70.0, 0.0, 4.0, 1.6, 1.5)
    boxes = [ok, above_horizon, nan_box, inverted, cut_off, far]
    result = range_boxes(camera, boxes, ['Car'] * 6, RangingConfig(max_range_m=60.0))
    np.testing.assert_array_equal(result.status, [
        STATUS_OK, STATUS_ABOVE_HORIZON, STATUS_INVALID_BOX, STATUS_INVALID_BOX,
        STATUS_CUT_OFF_BOTTOM, STATUS_BEYOND_MAX_RANGE])
    for i in (1, 2, 3):  # no garbage numbers where there is no answer
        assert np.isnan(result.longitudinal_m[i]) and np.isnan(result.lateral_m[i])
        assert np.all(np.isnan(result.left_ground_m[i]))
    # Cut off: the image's bottom row (an upper bound) is not the answer; the size cues are.
    image_bottom = camera.pixel_to_road([[(near[0] + near[2]) / 2, 374.0]])[0, 0]
    assert image_bottom > 4.0
    assert result.longitudinal_m[4] == pytest.approx(2.0, abs=0.4)
    assert result.cues_used[4] & RangedObject.CUE_WIDTH
    assert not result.cues_used[4] & RangedObject.CUE_ROAD_CONTACT
    assert result.longitudinal_m[5] == pytest.approx(70.0, abs=7.0)
    assert np.isfinite(result.longitudinal_m[[0, 4, 5]]).all()


def test_empty_frame_and_mismatched_classes(camera):
    assert len(range_boxes(camera, np.zeros((0, 4)), [])) == 0
    with pytest.raises(ValueError, match='class names'):
        range_boxes(camera, [[1, 200, 50, 250]], ['Car', 'Car'])


def test_bad_ranging_config_names_the_field():
    with pytest.raises(ValueError, match='method'):
        RangingConfig(method='magic')
    with pytest.raises(ValueError, match='max_range_m'):
        RangingConfig(max_range_m=-1.0)


def test_near_face_lateral_anchors_on_the_outer_edge():
    left = np.array([8.0, 1.0, -3.0, 3.0])
    right = np.array([5.0, -0.8, -6.0, 1.0])
    width = np.array([1.6, 1.6, 1.6, np.nan])
    lateral = near_face_lateral(left, right, width, 0.0)
    # left of the camera: 8 - 0.8; straddling: midpoint; right: -6 + 0.8; no prior: midpoint
    np.testing.assert_allclose(lateral, [7.2, 0.1, -5.2, 2.0])


def test_a_box_below_the_image_is_cut_off_and_never_behind_the_bumper(camera):
    # Issue 15 item 8: the old code gave -1.65 m for a box whose bottom is below the image.
    near = object_box(camera, 1.0, 0.0, 4.0, 1.6, 1.5)
    below = [near[0], 200.0, near[2], 700.0]
    result = range_boxes(camera, [near, below], ['Car', 'Car'], FUSED)
    np.testing.assert_array_equal(result.status, [STATUS_CUT_OFF_BOTTOM] * 2)
    assert np.all(result.longitudinal_m >= 0.0)
    assert result.longitudinal_m[0] == pytest.approx(1.0, abs=0.5)
    assert np.all(np.isfinite(result.longitudinal_std_m))


def test_boxes_outside_the_image_are_invalid(camera):
    # Issue 15 item 8: a box far outside was OK with lateral -12474 m.
    boxes = [[20000.0, 200.0, 20100.0, 260.0], [-300.0, 200.0, -100.0, 260.0],
             [400.0, 200.0, 500.0, 5000.0], object_box(camera, 15.0, 0.0, 4.0, 1.6, 1.5)]
    result = range_boxes(camera, boxes, ['Car'] * 4, FUSED)
    np.testing.assert_array_equal(result.status[:3], [STATUS_INVALID_BOX] * 3)
    assert result.status[3] == STATUS_OK
    assert np.all(np.isnan(result.lateral_m[:3]))
    assert any('outside' in reason for reason in result.invalid_reasons)


def test_a_box_at_the_image_side_is_truncated(camera):
    box = object_box(camera, 5.0, 6.0, 4.0, 1.6, 1.5)
    assert box[0] < 0  # the car reaches out of the image on the left
    result = range_boxes(camera, [box], ['Car'], FUSED)
    assert result.status[0] == STATUS_TRUNCATED_SIDE
    assert not result.cues_used[0] & RangedObject.CUE_WIDTH
    assert result.longitudinal_m[0] == pytest.approx(5.0, abs=1.5)


def test_a_van_called_truck_is_not_ranged_with_the_truck_prior(camera):
    # A van (2.0 m high, 1.9 m wide) 30 m ahead, detected as Truck: the old code put it at
    # 58 m (Truck height 3.25 m). Its road contact and width agree only with a van's size.
    box = object_box(camera, 30.0, 0.0, 0.001, 1.9, 2.0)
    result = range_boxes(camera, [box], ['Truck'], FUSED)
    assert result.longitudinal_m[0] == pytest.approx(30.0, abs=3.0)
    assert result.class_used[0] == 'Van'


def test_sigmas_are_filled_and_grow_with_distance(camera):
    boxes = [object_box(camera, x, 0.5, 4.0, 1.7, 1.5) for x in (6.0, 15.0, 30.0, 45.0)]
    result = range_boxes(camera, boxes, ['Car'] * 4, FUSED)
    assert np.all(result.longitudinal_std_m > 0) and np.all(result.lateral_std_m > 0)
    assert np.all(np.diff(result.longitudinal_std_m) > 0)
    assert np.all(result.cues_used & RangedObject.CUE_ROAD_CONTACT)
    assert np.all(result.cues_used & RangedObject.CUE_HEIGHT)
    np.testing.assert_allclose(result.width_m, 1.7, atol=0.15)


def test_a_box_that_ends_at_the_wheels_is_moved_to_the_near_face(camera):
    # A detector's box of a car seen from behind ends at its wheels' contact, the overhang
    # (0.7 m) behind the near face, not at the near face's road line as a 3D label does.
    near_x = 7.0
    label = object_box(camera, near_x, 0.2, 4.0, CAR.width_m, CAR.height_m)
    wheels_row = camera.road_to_pixel([[near_x + CAR.overhang_m, 0.2]])[0, 1]
    detector = [label[0], label[1], label[2], wheels_row]
    visible = range_boxes(camera, [detector], ['Car'], RangingConfig(box_bottom='visible'))
    as_label = range_boxes(camera, [detector], ['Car'], RangingConfig(box_bottom='near_face'))
    assert visible.longitudinal_m[0] == pytest.approx(near_x, abs=0.25)
    assert as_label.longitudinal_m[0] > near_x + 0.4
    with pytest.raises(ValueError, match='box_bottom'):
        RangingConfig(box_bottom='wheels')
