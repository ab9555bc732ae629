# SPDX-License-Identifier: Apache-2.0
"""A pinhole camera mounted on a vehicle, looking at a flat road.

Frames (see CONTRIBUTING.md):
- camera frame: the optical frame of the camera whose images are ranged (x right, y down,
  z forward), origin at its optical centre.
- reference frame: the frame whose points the 3x4 projection P = K [I | t] maps to
  pixels; same axes, origin at -t from the optical centre. For a monocular ROS camera it
  is the camera itself (t = 0). For KITTI's P_rect_02 it is the rectified camera 0 frame,
  the frame of the KITTI labels; camera 2 sits 6 cm to its left.
- vehicle frame (REP 103): x forward, y left, z up, origin on the road below the middle
  of the front bumper. It hangs off the camera's optical centre (KITTI: camera 2, as
  safedrive_bag_tools does for the ground truth): camera_height_m above the road,
  camera_to_bumper_m behind the bumper, camera_lateral_offset_m left of the centre line,
  tilted by pitch and roll.

The road is the plane z = 0 of the vehicle frame, so pixel <-> road point is the
homography H = P @ T[:, (x, y, 1)], as in the paper; every point is also a point on a
pixel's viewing ray at some camera depth (distance along the optical axis), which is how
ranging.py combines several cues for the same object.
"""
from dataclasses import dataclass

import numpy as np
from safedrive_common.kitti import CAMERA_HEIGHT_M, CAMERA_TO_BUMPER_M

# Vehicle axes (x fwd, y left, z up) -> level camera axes (x right, y down, z fwd).
VEHICLE_TO_LEVEL_CAMERA = np.array([[0.0, -1.0, 0.0],
                                    [0.0, 0.0, -1.0],
                                    [1.0, 0.0, 0.0]])


class CameraModelError(ValueError):
    """A projection matrix or mounting that cannot describe a camera looking at a road."""


@dataclass(frozen=True)
class CameraMount:
    """Where the camera's optical centre sits on the vehicle (metres, radians)."""

    camera_height_m: float = CAMERA_HEIGHT_M        # KITTI (safedrive_common.kitti)
    camera_to_bumper_m: float = CAMERA_TO_BUMPER_M  # KITTI does not say; see README
    camera_lateral_offset_m: float = 0.0  # positive: camera left of the centre line
    pitch_rad: float = 0.0               # positive: camera looks down at the road
    roll_rad: float = 0.0                # about the optical axis, right-handed (x toward y)


def _rotation_x(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _rotation_z(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def validate_projection(P):
    """P as a float (3, 4) array, or CameraModelError saying what is wrong with it.

    A rectified camera's P (ROS CameraInfo.p, KITTI P_rect_xx) is K' [I | t]: its left
    3x3 block is upper triangular with positive focal lengths and P[2, 2] = 1.
    """
    P = np.asarray(P, dtype=float)
    if P.size != 12:
        raise CameraModelError(f'P has {P.size} values; expected 12 (3x4)')
    P = P.reshape(3, 4)
    if not np.all(np.isfinite(P)):
        raise CameraModelError('P contains NaN or infinite values')
    K = P[:, :3]
    if not (K[0, 0] > 0 and K[1, 1] > 0):
        raise CameraModelError(f'P has focal lengths fx={K[0, 0]}, fy={K[1, 1]}; '
                               'expected both > 0 (all-zero P: camera not calibrated)')
    if abs(K[2, 2] - 1.0) > 1e-6 or np.any(np.abs(K[[1, 2, 2], [0, 0, 1]]) > 1e-9):
        raise CameraModelError('P[:, :3] is not a rectified camera matrix '
                               '[[fx, s, cx], [0, fy, cy], [0, 0, 1]]')
    return P


class CameraModel:
    """Projection between pixels, viewing rays and the road plane of one camera."""

    def __init__(self, P, mount=CameraMount(), image_size=None):
        self.P = validate_projection(P)
        if not mount.camera_height_m > 0:
            raise CameraModelError(
                f'camera_height_m = {mount.camera_height_m}; expected > 0')
        self.mount = mount
        self.image_size = image_size  # (width, height) in pixels, or None when unknown
        self.K = self.P[:, :3]
        self.K_inv = np.linalg.inv(self.K)
        # P = K [I | t]: the optical centre in the reference frame is -t.
        self.center_ref = -self.K_inv @ self.P[:, 3]
        # Reference frame <- vehicle frame: p_ref = R @ p_veh + t, with the optical centre
        # at the mount's position.
        level_from_camera = _rotation_x(-mount.pitch_rad) @ _rotation_z(mount.roll_rad)
        self.R_ref_from_vehicle = level_from_camera.T @ VEHICLE_TO_LEVEL_CAMERA
        center_veh = np.array([-mount.camera_to_bumper_m, mount.camera_lateral_offset_m,
                               mount.camera_height_m])
        self.t_ref_from_vehicle = self.center_ref - self.R_ref_from_vehicle @ center_veh
        P_vehicle = self.P @ np.vstack([
            np.column_stack([self.R_ref_from_vehicle, self.t_ref_from_vehicle]),
            [0.0, 0.0, 0.0, 1.0]])
        self.H = P_vehicle[:, [0, 1, 3]]          # road (x, y, 1) -> pixel
        self.H_inv = np.linalg.inv(self.H)         # pixel -> road (x, y, 1)

    # --- frames -----------------------------------------------------------------------
    def vehicle_to_reference(self, points_veh):
        return np.asarray(points_veh, float) @ self.R_ref_from_vehicle.T \
            + self.t_ref_from_vehicle

    def reference_to_vehicle(self, points_ref):
        return (np.asarray(points_ref, float) - self.t_ref_from_vehicle) \
            @ self.R_ref_from_vehicle

    # --- pixels and road ----------------------------------------------------------------
    def project_reference(self, points_ref):
        """(N, 3) reference-frame points -> (N, 2) pixels (NaN behind the camera)."""
        points = np.atleast_2d(np.asarray(points_ref, float))
        homogeneous = np.column_stack([points, np.ones(len(points))]) @ self.P.T
        with np.errstate(divide='ignore', invalid='ignore'):
            pixels = homogeneous[:, :2] / homogeneous[:, 2:3]
        pixels[homogeneous[:, 2] <= 0] = np.nan
        return pixels

    def project_vehicle(self, points_veh):
        return self.project_reference(self.vehicle_to_reference(points_veh))

    def road_to_pixel(self, road_xy):
        """(N, 2) road points (vehicle x, y; z = 0) -> (N, 2) pixels."""
        road_xy = np.atleast_2d(np.asarray(road_xy, float))
        return self.project_vehicle(np.column_stack([road_xy, np.zeros(len(road_xy))]))

    def ray_depth_to_reference(self, pixels, depth):
        """Points at camera depth `depth` (distance along the optical axis) on the rays of
        `pixels` ((N, 2)), in the reference frame."""
        pixels = np.atleast_2d(np.asarray(pixels, float))
        rays = np.column_stack([pixels, np.ones(len(pixels))]) @ self.K_inv.T  # z = 1
        return self.center_ref + rays * np.asarray(depth, float).reshape(-1, 1)

    def ray_depth_to_vehicle(self, pixels, depth):
        return self.reference_to_vehicle(self.ray_depth_to_reference(pixels, depth))

    def road_depth(self, pixels):
        """Camera depth where each pixel's ray meets the road; NaN when it never does
        (pixel at or above the horizon, or NaN pixel)."""
        pixels = np.atleast_2d(np.asarray(pixels, float))
        rays_ref = np.column_stack([pixels, np.ones(len(pixels))]) @ self.K_inv.T
        # Height above the road of centre + depth * ray: z0 + depth * dz = 0.
        z0 = self.center_vehicle[2]
        dz = rays_ref @ self.R_ref_from_vehicle[:, 2]  # vehicle z of each ray direction
        with np.errstate(divide='ignore', invalid='ignore'):
            depth = -z0 / dz
        depth[~(depth > 0) | ~np.isfinite(depth)] = np.nan
        return depth

    def pixel_to_road(self, pixels):
        """(N, 2) pixels -> (N, 2) road points (vehicle x, y); NaN where no ground hit."""
        pixels = np.atleast_2d(np.asarray(pixels, float))
        depth = self.road_depth(pixels)
        return self.ray_depth_to_vehicle(pixels, depth)[:, :2]

    def horizon_row(self, column):
        """Image row of the horizon (the road's vanishing line) at `column`."""
        # The vanishing line is the third row of H^-1: l . (u, v, 1) = 0.
        line = self.H_inv[2]
        return -(line[0] * column + line[2]) / line[1]

    @property
    def center_vehicle(self):
        """The optical centre in the vehicle frame."""
        return self.reference_to_vehicle(self.center_ref[None, :])[0]

    @property
    def focal_y(self):
        return self.K[1, 1]
