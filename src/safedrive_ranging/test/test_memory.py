# SPDX-License-Identifier: Apache-2.0
"""The width memory: a car seen whole, then cut off at the bottom as we close in."""
import numpy as np
import pytest

from safedrive_common.kitti import read_raw_camera_calibration
from safedrive_ranging.camera_model import CameraModel, CameraMount
from safedrive_ranging.pitch import HorizonEstimator
from safedrive_ranging.ranging import RangingConfig, STATUS_CUT_OFF_BOTTOM, STATUS_OK

WIDTH_M, HEIGHT_M = 1.85, 1.47   # wider than the Car prior's 1.68 m (a Passat)


def lead_box(camera, near_x):
    corners = np.array([[near_x, y, z] for y in (-WIDTH_M / 2, WIDTH_M / 2)
                        for z in (0.0, HEIGHT_M)])
    pixels = camera.project_vehicle(corners)
    return [*pixels.min(axis=0), *np.minimum(pixels.max(axis=0), [1241.0, 374.0])]


@pytest.mark.parametrize('remember', [True, False])
def test_a_cut_off_car_keeps_the_width_it_showed_while_whole(kitti_dir, remember):
    calib = read_raw_camera_calibration(kitti_dir / 'raw' / '2011_09_26' / 'calib_cam_to_cam.txt')
    camera = CameraModel(calib.P_rect, CameraMount(), (calib.width, calib.height))
    ranger = HorizonEstimator(RangingConfig(), remember_widths=remember)
    distances = np.linspace(7.0, 2.5, 30)   # closing in, 0.1 s apart
    errors = {}
    for k, near_x in enumerate(distances):
        result, _ = ranger.range_frame(camera, [lead_box(camera, near_x)], ['Car'], 0.1 * k)
        errors[near_x] = (result.status[0], result.longitudinal_m[0] - near_x)
    cut = [e for status, e in errors.values() if status == STATUS_CUT_OFF_BOTTOM]
    assert len(cut) > 10 and errors[distances[0]][0] == STATUS_OK
    # With the memory, the width measured while whole (at the fused depth, whose height
    # cue is 4 % long for this low car); without, the class prior's 9 % narrower width.
    if remember:
        assert max(abs(e) for e in cut) < 0.2
    else:
        assert min(cut) < -0.2
