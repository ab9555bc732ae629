# SPDX-License-Identifier: Apache-2.0
"""The detector with the bundled YOLOv4-tiny on real photos and real KITTI frames."""
import cv2
import numpy as np
import pytest
from safedrive_common.kitti import read_raw_camera_calibration
from safedrive_detect.detector import Detector, DetectorConfig
from safedrive_detect.evaluation import evaluate, format_table
from safedrive_detect.models import sample_image


def _rgb(path):
    bgr = cv2.imread(str(path), cv2.IMREAD_COLOR)
    assert bgr is not None, path
    return np.ascontiguousarray(bgr[..., ::-1])


@pytest.fixture(scope='module')
def kitti_detector():
    return Detector(DetectorConfig())  # defaults: INT8 at 640x192 + band for KITTI's 1242x375


def test_bus_photo_has_a_bus_and_pedestrians():
    # An 810x1080 portrait photo: a square 640x640 input keeps its people large enough.
    detector = Detector(DetectorConfig(input_width=640, input_height=640))
    rgb = _rgb(sample_image('bus.jpg'))
    detections = detector.detect(rgb)
    for d in detections:
        print(d)
    height, width = rgb.shape[:2]
    buses = [d for d in detections if d.class_name == 'Truck' and d.model_label == 'bus']
    pedestrians = [d for d in detections if d.class_name == 'Pedestrian']
    assert buses and max(b.x2 - b.x1 for b in buses) > 0.5 * width
    assert len(pedestrians) >= 3
    for d in detections:
        assert 0 <= d.x1 < d.x2 <= width and 0 <= d.y1 < d.y2 <= height
        assert 0.25 <= d.score <= 1.0


def test_kitti_object_frames_recall_and_precision(kitti_detector, kitti_dir):
    totals, frames = evaluate(kitti_detector, kitti_dir / 'object' / 'training')
    print('\n' + format_table(totals, frames, 'YOLOv4-tiny (COCO), defaults, score >= 0.25'))
    # The 8 frames hold 7 countable cars and 2 pedestrians; the tiny model at 640x192 fp32
    # finds 5 of the cars (the other two are 30 and 33 px tall) and both pedestrians.
    assert totals['Car'].true_positives + totals['Car'].false_negatives == 7
    assert totals['Car'].recall >= 4 / 7
    assert totals['Car'].precision >= 0.8
    assert totals['Pedestrian'].recall >= 0.5
    assert totals['Pedestrian'].precision >= 0.5


def test_lead_car_in_drive_0052_frame_0(kitti_detector, kitti_dir):
    day = kitti_dir / 'raw' / '2011_09_26'
    rgb = _rgb(day / '2011_09_26_drive_0052_sync' / 'image_02' / 'data' / '0000000000.png')
    principal_x = read_raw_camera_calibration(day / 'calib_cam_to_cam.txt').P_rect[0, 2]
    detections = kitti_detector.detect(rgb)
    for d in detections:
        print(d)
    # The lead car (a VW Passat a few metres ahead): a large Car box straddling the
    # principal point's column, its bottom in the lower part of the image.
    lead = [d for d in detections if d.class_name == 'Car' and d.x1 < principal_x < d.x2
            and d.y2 - d.y1 > 80 and d.y2 > 0.75 * rgb.shape[0]]
    assert len(lead) == 1
    assert lead[0].score > 0.5
