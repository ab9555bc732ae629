# SPDX-License-Identifier: Apache-2.0
"""Lidar ego speed: known motions of a real scan, and drive 0002 against its oxts vf."""
import numpy as np
import pytest
from safedrive_bag_tools import kitti_raw
from safedrive_bag_tools.lidar_odometry import ego_motion, fit_ground_plane, preprocess


def scan(drive, frame):
    return kitti_raw.read_velodyne(drive / 'velodyne_points' / 'data' / f'{frame:010d}.bin')


def moved(points, forward_m, yaw_rad):
    """The scan as seen after the sensor drove forward_m and turned by yaw_rad."""
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    rotation = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    out = points.copy()
    # Static world points in the new sensor frame: R^T (p - t).
    out[:, :3] = (points[:, :3] - [forward_m, 0, 0]) @ rotation
    return out


def test_road_plane_is_found_under_the_velodyne(drive_0002):
    a, b, c = fit_ground_plane(scan(drive_0002, 0)[:, :3].astype(float))
    assert c == pytest.approx(-1.73, abs=0.1) and abs(a) < 0.05 and abs(b) < 0.05
    kept = preprocess(scan(drive_0002, 0))
    height = kept[:, 2] - (a * kept[:, 0] + b * kept[:, 1] + c)
    assert len(kept) > 1000 and height.min() > 0.2   # the road (and 0.3 m above) is gone


@pytest.mark.parametrize('forward_m, yaw_rad', [(0.0, 0.0), (0.9, 0.0), (2.5, 0.03)])
def test_known_motion_of_a_real_scan_is_recovered(drive_0002, forward_m, yaw_rad):
    first = scan(drive_0002, 3)
    (motion,) = ego_motion([first, moved(first, forward_m, yaw_rad)], [0.0, 0.1])
    assert motion.transform[0, 3] == pytest.approx(forward_m, abs=0.02)
    assert motion.yaw_rate_rps * 0.1 == pytest.approx(yaw_rad, abs=0.002)


def test_speed_of_drive_0002_against_oxts(drive_0002):
    frames = list(range(10))
    stamps = kitti_raw.read_timestamps(drive_0002 / 'velodyne_points' / 'timestamps.txt',
                                       frames)
    motions = ego_motion([scan(drive_0002, f) for f in frames], [s * 1e-9 for s in stamps])
    lidar = np.array([m.velocity_mps[0] for m in motions])
    oxts = np.array([kitti_raw.read_oxts(drive_0002 / 'oxts' / 'data' / f'{f:010d}.txt')['vf']
                     for f in frames])
    # A scan pair measures the mean speed over its interval: compare with the mean vf.
    error = lidar - (oxts[1:] + oxts[:-1]) / 2
    print(f'lidar ego speed vs oxts vf, drive 0002 ({len(error)} scan pairs, vf '
          f'{oxts.min():.2f}-{oxts.max():.2f} m/s): mean error {error.mean():+.3f} m/s, '
          f'mean |error| {np.abs(error).mean():.3f} m/s, max |error| {np.abs(error).max():.3f}')
    # Measured: mean |error| 0.08 m/s, max 0.14 m/s (point-to-plane); about 2x margin.
    assert np.abs(error).max() < 0.3
    assert np.abs(error).mean() < 0.15
