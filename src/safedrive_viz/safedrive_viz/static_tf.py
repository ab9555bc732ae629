# SPDX-License-Identifier: Apache-2.0
"""The camera mount as a TF edge (no rclpy): base_link -> camera optical frame."""
import numpy as np
from safedrive_bag_tools.frames import CameraMount, rotation_to_quaternion


def mount_transform(height_m, to_bumper_m):
    """(translation xyz, quaternion xyzw) of the camera optical frame in base_link."""
    if not height_m > 0:
        raise ValueError(f'camera_height_m = {height_m}; expected > 0')
    matrix = CameraMount(height_m=height_m, to_bumper_m=to_bumper_m).camera_to_vehicle()
    return tuple(float(v) for v in matrix[:3, 3]), tuple(
        float(v) for v in rotation_to_quaternion(matrix[:3, :3]))


def apply(translation, quaternion, points):
    """Points of the child frame in the parent frame (for tests and checks)."""
    from safedrive_bag_tools.frames import quaternion_to_rotation
    R = quaternion_to_rotation(quaternion)
    return np.asarray(points, float) @ R.T + np.asarray(translation)
