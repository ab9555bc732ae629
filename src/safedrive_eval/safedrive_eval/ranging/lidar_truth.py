# SPDX-License-Identifier: Apache-2.0
"""Lidar ground truth for the detections of a KITTI raw drive (no labels needed).

For one detection box: the velodyne points of the same frame that project into the box
(shrunk by 10 % per side, so background at its edges stays out), above the road
(0.3-3.5 m in the vehicle frame) and in front of the camera, split into clusters at gaps
of 0.7 m along x; the nearest cluster that spans half the box's width and holds 10 % of its
points (at least 8) is the object (so a nearer occluder covering part of the box is not
taken for it); its near face is the cluster's 3rd percentile of x, its lateral the median
y of the points within 0.4 m of that face. A cluster at a depth where the box would be
less than 0.8 m or more than 5 m high is not the box's object.
Points move from the velodyne to the vehicle frame as the camera model's reference frame
(rectified camera 0): P_rect_02 R_rect_00 [R|T]_velo_to_cam, then reference_to_vehicle.
"""
from pathlib import Path

import numpy as np
from safedrive_common.kitti import read_calib_file, read_raw_camera_calibration

MIN_HEIGHT_M, MAX_HEIGHT_M = 0.3, 3.5
SHRINK = 0.10
GAP_M = 0.7          # a gap this long along x separates two objects
MIN_POINTS = 8
MIN_SHARE = 0.10     # of the box's points
MIN_SPAN = 0.5       # of the box's width, in image columns
MIN_HEIGHT_OBJECT_M = 0.8


class RawDrive:
    """Frames, calibration and velodyne scans of a KITTI raw drive (synced layout)."""

    def __init__(self, drive_dir):
        self.drive_dir = Path(drive_dir)
        day = self.drive_dir.parent
        self.calibration = read_raw_camera_calibration(day / 'calib_cam_to_cam.txt')
        velo = read_calib_file(day / 'calib_velo_to_cam.txt')
        self.velo_to_ref = np.eye(4)
        self.velo_to_ref[:3, :3] = velo['R'].reshape(3, 3)
        self.velo_to_ref[:3, 3] = velo['T'].reshape(3)
        rect = np.eye(4)
        rect[:3, :3] = self.calibration.R_rect
        self.velo_to_ref = rect @ self.velo_to_ref
        self.scans = sorted((self.drive_dir / 'velodyne_points' / 'data').glob('*.bin'))
        if not self.scans:
            raise FileNotFoundError(f'{self.drive_dir}: no velodyne_points/data/*.bin')

    def points_reference(self, frame):
        """(N, 3) velodyne points of one frame in the rectified camera-0 frame."""
        raw = np.fromfile(self.scans[frame], dtype=np.float32).reshape(-1, 4)[:, :3]
        homogeneous = np.column_stack([raw, np.ones(len(raw))]) @ self.velo_to_ref.T
        return homogeneous[:, :3]


def box_truth(camera, points_ref, boxes):
    """(N, 2) vehicle (x, y) of the near face of each box's object; NaN where the lidar has
    no cluster in the box (out of its field of view, too far, too small)."""
    boxes = np.asarray(boxes, float).reshape(-1, 4)
    out = np.full((len(boxes), 2), np.nan)
    ahead = points_ref[:, 2] > 0.5
    points_ref = points_ref[ahead]
    pixels = camera.project_reference(points_ref)
    vehicle = camera.reference_to_vehicle(points_ref)
    above = (vehicle[:, 2] > MIN_HEIGHT_M) & (vehicle[:, 2] < MAX_HEIGHT_M)
    for i, (x1, y1, x2, y2) in enumerate(boxes):
        dx, dy = SHRINK * (x2 - x1), SHRINK * (y2 - y1)
        inside = above & (pixels[:, 0] > x1 + dx) & (pixels[:, 0] < x2 - dx) \
            & (pixels[:, 1] > y1 + dy) & (pixels[:, 1] < y2 - dy)
        # Camera depth -> metric box height: the object must be the size of a road user.
        height_at = (y2 - y1) / camera.focal_y
        cluster = _object_cluster(vehicle[inside, :2], pixels[inside, 0], x2 - x1 - 2 * dx,
                                  height_at, -camera.center_vehicle[0])
        if cluster is None:
            continue
        near_x = np.percentile(cluster[:, 0], 3)
        face = cluster[cluster[:, 0] < near_x + 0.4]
        out[i] = near_x, np.median(face[:, 1])
    return out


def _object_cluster(xy, columns, box_width_px, height_per_depth, camera_behind_m):
    """The box's object among the points in it: clusters split at gaps > GAP_M along x;
    the nearest one that spans at least half the box's width in the image and holds a
    fair share of the points (an occluder nearer than the object covers only part of
    the box: the lead car's roof under the box of a car beyond it), at a depth where the
    box is 0.8-5 m high (a road user's size)."""
    if len(xy) < MIN_POINTS:
        return None
    order = np.argsort(xy[:, 0])
    xy, columns = xy[order], columns[order]
    splits = np.where(np.diff(xy[:, 0]) > GAP_M)[0] + 1
    need = max(MIN_POINTS, int(MIN_SHARE * len(xy)))
    candidates = []
    for part in np.split(np.arange(len(xy)), splits):
        depth = np.median(xy[part, 0]) + camera_behind_m
        if len(part) < need or not MIN_HEIGHT_OBJECT_M <= height_per_depth * depth <= 5.0:
            continue
        span = np.ptp(columns[part]) / max(box_width_px, 1.0)
        candidates.append((part, span))
        if span >= MIN_SPAN:
            return xy[part]
    if not candidates:
        return None
    return xy[max(candidates, key=lambda c: len(c[0]))[0]]


def lead_index(boxes, class_names, principal_x, longitudinal_m):
    """The lead car: the nearest Car box spanning the principal point's column."""
    candidates = [i for i, (box, name) in enumerate(zip(boxes, class_names))
                  if name == 'Car' and box[0] < principal_x < box[2]
                  and np.isfinite(longitudinal_m[i])]
    return min(candidates, key=lambda i: longitudinal_m[i], default=None)
