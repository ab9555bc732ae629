# SPDX-License-Identifier: Apache-2.0
"""The cut-off decision and its distance on real KITTI drive 0052, against the velodyne.

Detector boxes (safedrive_detect via safedrive_eval.tracker.kitti_check, cached in .cache) of the
lead car: in frames 0-16 its road contact is in view, from frame 25 on it is below the
image's last row (lidar 4.24 m and nearer, the image's bottom row sees the road at 4.27 m),
and the boxes stop 4-10 px short of the image bottom.
"""
from pathlib import Path

import numpy as np
import pytest

from safedrive_eval.ranging.lidar_truth import box_truth, lead_index, RawDrive
from safedrive_eval.tracker.kitti_check import detect_drive
from safedrive_ranging.camera_model import CameraModel
from safedrive_ranging.ranging import range_boxes, STATUS_CUT_OFF_BOTTOM, STATUS_OK
from safedrive_ranging.settings import from_values, load_params_file

CACHE = Path(__file__).resolve().parents[3] / '.cache' / 'tracker'
FRAMES = (0, 5, 10, 15, 30, 40, 50, 60, 70, 77)


@pytest.fixture(scope='module')
def drive(kitti_dir):
    path = kitti_dir / 'raw' / '2011_09_26' / '2011_09_26_drive_0052_sync'
    return path, RawDrive(path), detect_drive(path, CACHE)


def test_lead_car_cut_off_decision_and_distance_against_the_lidar(drive):
    _, raw, detections = drive
    mount, config = from_values(load_params_file())
    c = raw.calibration
    camera = CameraModel(c.P_rect, mount, (c.width, c.height))
    bottom_row_m = camera.pixel_to_road([[c.P_rect[0, 2], c.height - 1]])[0, 0]
    assert bottom_row_m == pytest.approx(4.27, abs=0.05)
    for frame in FRAMES:
        boxes = np.array([[b.x1, b.y1, b.x2, b.y2] for b in detections[frame]])
        names = [b.class_name for b in detections[frame]]
        truth = box_truth(camera, raw.points_reference(frame), boxes)
        lead = lead_index(boxes, names, c.P_rect[0, 2], truth[:, 0])
        assert lead is not None, frame
        result = range_boxes(camera, boxes, names, config)
        lidar_m = truth[lead, 0]
        expected = STATUS_CUT_OFF_BOTTOM if lidar_m < bottom_row_m else STATUS_OK
        assert result.status[lead] == expected, (frame, lidar_m, boxes[lead])
        error = result.longitudinal_m[lead] - lidar_m
        assert abs(error) < 0.5, (frame, lidar_m, result.longitudinal_m[lead])
        assert abs(error) < 2.5 * result.longitudinal_std_m[lead], frame
        if expected == STATUS_CUT_OFF_BOTTOM:
            # Never the bottom row's distance (the old answer: 4.4-4.8 m for 2.5-4.3 m).
            bound = result.road_depth_m[lead] - mount.camera_to_bumper_m
            assert result.longitudinal_m[lead] < bound - 0.1, frame
