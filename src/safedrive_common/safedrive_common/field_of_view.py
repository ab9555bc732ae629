# SPDX-License-Identifier: Apache-2.0
"""Which ground points a camera sees: the horizontal field of view on the road plane.

A point (vehicle x forward, y left) is in view when it lies in front of the camera and
between the bearings of the image's left and right edges, seen from the optical centre,
and (when a ranging limit is given) no farther than that longitudinally. The bearings
come from the rectified projection P (fx, cx) and the image width, assuming the optical
axis points along vehicle x (level mount, no yaw: the KITTI cameras, safedrive's default
mount); the camera's pitch and roll hardly move the left and right edges on the road.
Pure numpy, vectorised over points.
"""
from dataclasses import dataclass
import math

import numpy as np


@dataclass(frozen=True)
class FieldOfView:
    camera_x_m: float          # optical centre in the vehicle frame [m]
    camera_y_m: float
    left_bearing_rad: float    # bearing of the image's left edge (positive: to the left)
    right_bearing_rad: float   # bearing of the right edge (negative for a normal camera)
    max_range_m: float = math.inf   # beyond this longitudinal distance: out of range

    def __post_init__(self):
        values = (self.camera_x_m, self.camera_y_m, self.left_bearing_rad,
                  self.right_bearing_rad)
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f'field of view needs finite values, got {values}')
        if not (-math.pi / 2 < self.right_bearing_rad < self.left_bearing_rad < math.pi / 2):
            raise ValueError(
                f'field of view bearings right {self.right_bearing_rad:.3f} rad, left '
                f'{self.left_bearing_rad:.3f} rad: expected -pi/2 < right < left < pi/2')
        if not self.max_range_m > 0:
            raise ValueError(f'max_range_m = {self.max_range_m}; expected > 0')

    @classmethod
    def from_projection(cls, P, image_width_px, camera_xy_m, max_range_m=math.inf):
        """From a rectified 3x4 (or 3x3) projection's fx, cx and the image width [px]."""
        P = np.asarray(P, float).reshape(3, -1)
        fx, cx = P[0, 0], P[0, 2]
        if not (fx > 0 and image_width_px > 0):
            raise ValueError(f'fx = {fx}, image width = {image_width_px}: expected both > 0')
        # Pixel column u looks along camera x = (u - cx) / fx per unit depth; camera x is
        # vehicle -y, so its bearing is -atan((u - cx) / fx).
        return cls(float(camera_xy_m[0]), float(camera_xy_m[1]),
                   left_bearing_rad=math.atan(cx / fx),
                   right_bearing_rad=-math.atan((image_width_px - cx) / fx),
                   max_range_m=float(max_range_m))

    def contains(self, x_m, y_m, margin_m=0.0):
        """Boolean array: the points are in view, counting `margin_m` [m] beside the edges
        (an object's extent: its reference point may be outside while part of it shows)."""
        dx = np.asarray(x_m, float) - self.camera_x_m
        dy = np.asarray(y_m, float) - self.camera_y_m
        distance = np.hypot(dx, dy)
        with np.errstate(divide='ignore', invalid='ignore'):
            slack = np.arcsin(np.clip(np.asarray(margin_m, float) / distance, 0.0, 1.0))
        bearing = np.arctan2(dy, dx)
        in_front = dx > 0.0
        inside = ((bearing <= self.left_bearing_rad + slack)
                  & (bearing >= self.right_bearing_rad - slack))
        near_enough = np.asarray(x_m, float) <= self.max_range_m
        return (in_front | (distance <= margin_m)) & inside & near_enough
