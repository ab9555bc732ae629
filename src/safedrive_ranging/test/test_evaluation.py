# SPDX-License-Identifier: Apache-2.0
"""Ground truth from KITTI labels, matching and error tables."""
import math

import numpy as np
import pytest

from safedrive_common.kitti import ObjectLabel, read_object_calibration, read_object_labels
from safedrive_ranging import evaluation
from safedrive_ranging.camera_model import CameraModel, CameraMount

SIMPLE_P = np.array([[700.0, 0.0, 600.0, 0.0], [0.0, 700.0, 180.0, 0.0], [0.0, 0.0, 1.0, 0.0]])


def label(x, z, length, width, ry, kind='Car'):
    return ObjectLabel(kind, 0.0, 0, 0.0, (0, 0, 10, 10), (1.5, width, length), (x, 1.65, z),
                       ry)


@pytest.fixture
def camera():
    return CameraModel(SIMPLE_P, CameraMount(camera_height_m=1.65, camera_to_bumper_m=2.0))


def test_truth_of_a_car_seen_from_behind_is_its_rear_face(camera):
    # ry = -pi/2: heading along camera +z (driving away); rear face 2.1 m nearer.
    truth = evaluation.kitti_label_truth(label(-1.5, 20.0, 4.2, 1.7, -math.pi / 2), camera)
    assert truth.longitudinal_m == pytest.approx(20.0 - 2.1 - 2.0)
    assert truth.lateral_m == pytest.approx(1.5)


def test_truth_of_a_crossing_car_is_its_side(camera):
    # ry = 0: heading along camera x (crossing left to right); the side faces us.
    truth = evaluation.kitti_label_truth(label(3.0, 12.0, 4.2, 1.7, 0.0), camera)
    assert truth.longitudinal_m == pytest.approx(12.0 - 0.85 - 2.0)
    assert truth.lateral_m == pytest.approx(-3.0)


def test_truth_of_a_real_kitti_label(kitti_dir):
    folder = kitti_dir / 'object' / 'training'
    calib = read_object_calibration(folder / 'calib' / '000003.txt')
    car = read_object_labels(folder / 'label_2' / '000003.txt')[0]
    camera = CameraModel(calib.P2, CameraMount())
    truth = evaluation.kitti_label_truth(car, camera)
    # Car 13.22 m ahead of cam 0, 4.15 m long, heading ~along z (ry = 1.62): its near face
    # ~2.07 m nearer; cam 2 is 6 cm left of cam 0 and 1.65 m behind the bumper.
    assert truth.longitudinal_m == pytest.approx(13.22 - 4.15 / 2 - 1.65, abs=0.02)
    assert truth.lateral_m == pytest.approx(-1.0 - 0.06, abs=0.12)


def test_iou_of_known_overlaps():
    overlaps = evaluation.iou((0, 0, 10, 10), [(0, 0, 10, 10), (5, 0, 15, 10), (20, 20, 30, 30)])
    np.testing.assert_allclose(overlaps, [1.0, 50 / 150, 0.0])


def test_matching_is_one_to_one_by_iou_and_class_family():
    truths = [(0, 0, 100, 100), (200, 0, 300, 100)]
    detections = [(5, 5, 100, 100), (0, 0, 90, 90), (200, 0, 300, 100), (400, 0, 500, 100)]
    matches = evaluation.match(detections, ['Car', 'Truck', 'Pedestrian', 'Car'], truths,
                               ['Van', 'Cyclist'])
    # Both vehicles overlap the van: the better one (IoU 0.90 against 0.81) takes it; the
    # pedestrian matches the cyclist (person family); the far car matches nothing.
    assert [(d, t) for d, t, _ in matches] == [(0, 0), (2, 1)]
    assert matches[0][2] == pytest.approx(0.9025)
    assert evaluation.match(detections[:1], ['Pedestrian'], truths[:1], ['Car']) == []
    assert evaluation.match(detections[:1], ['Car'], [(50, 50, 150, 150)], ['Car']) == []


def record(distance, lon_error, lat_error, kind='Car'):
    return evaluation.ErrorRecord('f', kind, distance, 0.0, lon_error, lat_error, 0)


def test_summary_rows_per_band_and_class():
    records = [record(5.0, 0.3, 0.1), record(8.0, -0.3, -0.1, 'Pedestrian'),
               record(20.0, 2.0, 0.5), record(40.0, -3.0, 1.0)]
    rows = {(name, band): values for name, band, *values in evaluation.summarise(records)}
    n, lon_rmse, lon_bias, lat_rmse, lat_bias = rows[('all', '<10 m')]
    assert (n, lon_rmse, lon_bias, lat_rmse, lat_bias) == pytest.approx((2, 0.3, 0.0, 0.1, 0.0))
    assert rows[('all', '10-30 m')][:3] == pytest.approx((1, 2.0, 2.0))
    assert rows[('Car', 'all <50 m')][:3] == pytest.approx(
        (3, math.sqrt((0.09 + 4 + 9) / 3), (0.3 + 2 - 3) / 3))
    assert rows[('Pedestrian', '30-50 m')][0] == 0
    table = evaluation.format_table(evaluation.summarise(records))
    assert '< 0.9 yes' in table and '< 1.9 NO' in table and '< 3.7 yes' in table


def test_projected_box_of_a_board(camera):
    # A 2 m wide, 1 m high board 10 m ahead of the camera (8 m from the bumper).
    box = evaluation.projected_box(camera, (8.0, 0.0, 0.0), 0.0, 2.0, 1.0, 0.0)
    np.testing.assert_allclose(box, [600 - 70, 180 + 0.65 * 70, 600 + 70, 180 + 1.65 * 70])
    assert evaluation.projected_box(camera, (-5.0, 0.0, 0.0), 1.0, 1.0, 1.0, 0.0) is None
