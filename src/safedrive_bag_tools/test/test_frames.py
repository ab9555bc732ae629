# SPDX-License-Identifier: Apache-2.0
"""The vehicle frame of the ground truth is the ranging node's vehicle frame."""
from pathlib import Path

import numpy as np
import pytest
from safedrive_bag_tools.frames import (CAMERA_HEIGHT_M, CAMERA_TO_BUMPER_M, CameraMount,
                                        rectified_cam0_to_cam, transform_points)
from safedrive_common.kitti import read_raw_camera_calibration
from safedrive_common.params import file_section

RANGING_PARAMS = (Path(__file__).resolve().parents[2] / 'safedrive_ranging' / 'config'
                  / 'params.yaml')


def test_mount_agrees_with_the_ranging_defaults():
    if not RANGING_PARAMS.is_file():
        pytest.fail(f'{RANGING_PARAMS} not found: cannot check the shared camera mount')
    params = file_section(RANGING_PARAMS, 'ranging')
    assert params['camera_to_bumper_m'] == CAMERA_TO_BUMPER_M
    assert params['camera_height_m'] == CAMERA_HEIGHT_M
    assert params.get('camera_lateral_offset_m', 0.0) == 0.0   # frames.py: on the centre line


def test_camera_axes_map_to_rep_103():
    to_vehicle = CameraMount(height_m=1.5, to_bumper_m=2.0).camera_to_vehicle()
    # Optical centre, a point 10 m ahead, 1 m right, 1 m down (camera x right, y down).
    points = transform_points(to_vehicle, [[0, 0, 0], [0, 0, 10], [1, 0, 0], [0, 1, 0]])
    assert np.allclose(points, [[-2.0, 0, 1.5], [8.0, 0, 1.5], [-2.0, -1, 1.5],
                                [-2.0, 0, 0.5]])


def test_camera_2_sits_6_cm_left_of_camera_0(kitti_dir):
    camera = read_raw_camera_calibration(
        kitti_dir / 'raw' / '2011_09_26' / 'calib_cam_to_cam.txt')
    offset = rectified_cam0_to_cam(camera.P_rect)[:3, 3]
    # P = K [I | t] with the README's values: t_z = P[2,3], t_x = (P[0,3] - cx t_z) / fx.
    t_z = 0.002745884
    assert offset[2] == pytest.approx(t_z, abs=1e-9)
    assert offset[0] == pytest.approx((44.85728 - 609.5593 * t_z) / 721.5377, abs=1e-6)
    # X_cam2 = X_cam0 + t: camera 2's centre is at x = -0.06 m, i.e. 6 cm to the left.
    assert offset[0] == pytest.approx(0.06, abs=0.005) and abs(offset[1]) < 0.01
