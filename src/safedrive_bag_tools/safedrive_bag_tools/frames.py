# SPDX-License-Identifier: Apache-2.0
"""Frames and the rigid transforms between them (no ROS).

Vehicle frame (REP 103): x forward, y left, z up, origin on the road below the middle of
the front bumper. The rectified left colour camera (KITTI cam 2, optical frame: x right,
y down, z forward) is taken as mounted on the car's centre line, level, CAMERA_HEIGHT_M
above the road and CAMERA_TO_BUMPER_M behind the bumper: the same mount the monocular
ranging assumes, so ground truth and ranged objects are in one frame.
"""
from dataclasses import dataclass

import numpy as np
from safedrive_common.kitti import (CAMERA_HEIGHT_M, CAMERA_TO_BUMPER_M, KittiFormatError,
                                    read_calib_file)

VEHICLE_FRAME = 'base_link'
CAMERA_FRAME = 'camera_optical_frame'
VELODYNE_FRAME = 'velodyne'
IMU_FRAME = 'imu'
GPS_FRAME = 'gps'

# CAMERA_HEIGHT_M, CAMERA_TO_BUMPER_M: the KITTI camera mount, one definition shared with
# ranging (safedrive_common.kitti); test_frames.py also checks ranging's params.yaml.

# Camera optical axes expressed in the vehicle frame: columns are camera x, y, z.
CAMERA_TO_VEHICLE_ROTATION = np.array([[0.0, 0.0, 1.0],
                                       [-1.0, 0.0, 0.0],
                                       [0.0, -1.0, 0.0]])


@dataclass(frozen=True)
class CameraMount:
    height_m: float = CAMERA_HEIGHT_M
    to_bumper_m: float = CAMERA_TO_BUMPER_M

    def camera_to_vehicle(self):
        """4x4 transform of points from the camera optical frame to the vehicle frame."""
        transform = np.eye(4)
        transform[:3, :3] = CAMERA_TO_VEHICLE_ROTATION
        transform[:3, 3] = (-self.to_bumper_m, 0.0, self.height_m)
        return transform


def homogeneous(rotation, translation):
    transform = np.eye(4)
    transform[:3, :3] = rotation
    transform[:3, 3] = translation
    return transform


def read_velo_to_cam(path):
    """calib_velo_to_cam.txt -> 4x4 transform velodyne -> (unrectified) camera 0."""
    return read_rigid_calibration(path)


def read_rigid_calibration(path):
    """A KITTI R (9 values) + T (3) file (calib_velo_to_cam, calib_imu_to_velo) -> 4x4."""
    calib = read_calib_file(path)
    for key, size in (('R', 9), ('T', 3)):
        if key not in calib or calib[key].size != size:
            raise KittiFormatError(f'{path}: expected {key} with {size} values')
    return homogeneous(calib['R'].reshape(3, 3), calib['T'])


def rectified_cam0_to_cam(P_rect):
    """4x4 translation from rectified camera 0 to the rectified camera whose P this is.

    P_rect = K [I | t] with t the camera's offset, so t = K^-1 P[:, 3].
    """
    K = P_rect[:, :3]
    return homogeneous(np.eye(3), np.linalg.solve(K, P_rect[:, 3]))


def velodyne_to_vehicle(velo_to_cam0, camera_calibration, mount=CameraMount()):
    """4x4 transform velodyne -> vehicle frame through the calibrated camera 2."""
    return mount.camera_to_vehicle() @ velodyne_to_camera(velo_to_cam0, camera_calibration)


def transform_points(transform, points):
    """Apply a 4x4 transform to (N, 3) points."""
    points = np.asarray(points, dtype=float)
    return points @ transform[:3, :3].T + transform[:3, 3]


def velodyne_to_camera(velo_to_cam0, camera_calibration):
    """4x4 transform velodyne -> the rectified camera of camera_calibration (KITTI cam 2)."""
    rectify = homogeneous(camera_calibration.R_rect, np.zeros(3))
    return rectified_cam0_to_cam(camera_calibration.P_rect) @ rectify @ velo_to_cam0


def static_transforms(camera_calibration, velo_to_cam0=None, imu_to_velo=None,
                      mount=CameraMount()):
    """The drive's rigid chain as TF edges [(parent, child, 4x4 child -> parent points)].

    base_link -> camera_optical_frame (the mount) -> velodyne (calib_velo_to_cam, R_rect_00
    and camera 2's offset) -> imu (calib_imu_to_velo) -> gps (the OXTS unit is one
    GPS/IMU box: identity). The calibrated camera 2 offset from camera 0 lives here, not in
    camera_info (which is monocular: P[:, 3] = 0).
    """
    edges = [(VEHICLE_FRAME, CAMERA_FRAME, mount.camera_to_vehicle())]
    if velo_to_cam0 is None:
        return edges
    edges.append((CAMERA_FRAME, VELODYNE_FRAME,
                  velodyne_to_camera(velo_to_cam0, camera_calibration)))
    if imu_to_velo is not None:
        edges.append((VELODYNE_FRAME, IMU_FRAME, imu_to_velo))
        edges.append((IMU_FRAME, GPS_FRAME, np.eye(4)))
    return edges


def rotation_to_quaternion(rotation):
    """(x, y, z, w) unit quaternion of the rotation nearest to a 3x3 matrix.

    Calibration matrices are only nearly orthonormal (printed to 7 digits); the SVD finds
    the nearest rotation before the conversion.
    """
    u, _, vt = np.linalg.svd(np.asarray(rotation, float))
    R = u @ np.diag([1.0, 1.0, np.linalg.det(u @ vt)]) @ vt
    trace = np.trace(R)
    if trace > 0:
        s = 2.0 * np.sqrt(1.0 + trace)
        q = [(R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s, s / 4]
    else:
        i = int(np.argmax(np.diag(R)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(1.0 + R[i, i] - R[j, j] - R[k, k])
        q = [0.0, 0.0, 0.0, (R[k, j] - R[j, k]) / s]
        q[i] = s / 4
        q[j] = (R[j, i] + R[i, j]) / s
        q[k] = (R[k, i] + R[i, k]) / s
    q = np.asarray(q)
    return q / np.linalg.norm(q) * (1 if q[3] >= 0 else -1)


def quaternion_to_rotation(q):
    x, y, z, w = np.asarray(q, float) / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
