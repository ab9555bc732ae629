# SPDX-License-Identifier: Apache-2.0
"""Ego speed from consecutive velodyne scans: point-to-plane ICP on ground-removed points.

For drives without oxts. The road plane gives no constraint along the road, so it is
removed first; what is left (buildings, poles, parked cars, also moving traffic) is
downsampled on a voxel grid and registered scan to scan with a trimmed ICP (the worst
matches, often moving objects, are dropped every iteration). Pure numpy/scipy, no ROS.
"""
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

# Expected road height in the velodyne frame (KITTI: velodyne 1.73 m above the road).
EXPECTED_GROUND_Z_M = -1.73


@dataclass(frozen=True)
class IcpSettings:
    min_range_m: float = 3.0          # inside: the ego car itself
    max_range_m: float = 40.0         # beyond: sparse points, poor matches
    ground_margin_m: float = 0.3      # points this close above the fitted road are dropped
    voxel_m: float = 0.15            # finer grids resolve more structure along the road
    max_iterations: int = 40
    max_match_distance_m: float = 0.6
    trim_fraction: float = 0.8        # keep the best 80% of matches each iteration
    tolerance_m: float = 1e-4
    # Coarse search for the start of ICP: forward displacements per scan (m), about
    # -10..40 m/s at 10 Hz. ICP alone locks onto 'no motion' from a far-off start.
    search_min_m: float = -1.0
    search_max_m: float = 4.0
    search_step_m: float = 0.1


@dataclass
class ScanMotion:
    """Motion of the vehicle from one scan to the next, in the earlier scan's frame."""

    transform: np.ndarray   # 4x4: points of the later scan -> earlier scan frame
    dt_s: float
    matched_points: int
    rms_m: float

    @property
    def velocity_mps(self):
        return self.transform[:3, 3] / self.dt_s

    @property
    def yaw_rate_rps(self):
        return float(np.arctan2(self.transform[1, 0], self.transform[0, 0]) / self.dt_s)


def fit_ground_plane(points, expected_z=EXPECTED_GROUND_Z_M, iterations=3):
    """(a, b, c) of the road z = a x + b y + c, fitted to points near the expected height."""
    candidates = points[np.abs(points[:, 2] - expected_z) < 0.5]
    if len(candidates) < 50:
        return np.array([0.0, 0.0, expected_z])
    plane = np.array([0.0, 0.0, expected_z])
    for band in (0.5, 0.2, 0.1)[:iterations]:
        height = candidates[:, 2] - candidates[:, :2] @ plane[:2] - plane[2]
        inliers = candidates[np.abs(height) < band]
        if len(inliers) < 50:
            break
        design = np.column_stack([inliers[:, 0], inliers[:, 1], np.ones(len(inliers))])
        plane = np.linalg.lstsq(design, inliers[:, 2], rcond=None)[0]
    return plane


def preprocess(scan, settings=IcpSettings()):
    """(N, 4) velodyne scan -> (M, 3) non-ground points on a voxel grid."""
    points = np.asarray(scan[:, :3], dtype=np.float64)
    distance = np.hypot(points[:, 0], points[:, 1])
    points = points[(distance > settings.min_range_m) & (distance < settings.max_range_m)]
    plane = fit_ground_plane(points)
    height = points[:, 2] - points[:, :2] @ plane[:2] - plane[2]
    points = points[height > settings.ground_margin_m]
    voxels = np.floor(points / settings.voxel_m).astype(np.int64)
    _, first = np.unique(voxels, axis=0, return_index=True)
    return points[np.sort(first)]


def surface_normals(points, tree, neighbours=10):
    """Unit normal of the local surface at each point (smallest principal axis)."""
    _, index = tree.query(points, k=neighbours)
    around = points[index] - points[index].mean(axis=1, keepdims=True)
    _, vectors = np.linalg.eigh(np.einsum('nki,nkj->nij', around, around))
    return vectors[:, :, 0]


def small_rotation(rotation_vector):
    """Rotation matrix of a rotation vector (Rodrigues)."""
    angle = np.linalg.norm(rotation_vector)
    if angle < 1e-12:
        return np.eye(3)
    k = rotation_vector / angle
    skew = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * skew + (1 - np.cos(angle)) * skew @ skew


def coarse_forward_guess(source, target_tree, settings=IcpSettings(), samples=1500):
    """4x4 pure forward shift that matches most `source` points onto the target."""
    step = max(1, len(source) // samples)
    subset = source[::step]
    shifts = np.arange(settings.search_min_m, settings.search_max_m + 1e-9,
                       settings.search_step_m)
    inliers = [np.count_nonzero(np.isfinite(target_tree.query(
        subset + [shift, 0.0, 0.0], distance_upper_bound=settings.voxel_m)[0]))
        for shift in shifts]
    guess = np.eye(4)
    guess[0, 3] = shifts[int(np.argmax(inliers))]
    return guess


def register(source, target, target_tree, target_normals, initial, settings=IcpSettings()):
    """Trimmed point-to-plane ICP: the 4x4 transform moving `source` onto `target`.

    Each step solves the linearised problem min sum(((R p + t) - q) . n)^2 over a small
    rotation and a translation. Directions the scene does not constrain (e.g. height,
    with the road removed) get the least-squares minimum-norm step: they stay put.
    """
    transform = initial.copy()
    rms, matched = float('nan'), 0
    for iteration in range(settings.max_iterations):
        # The match radius shrinks from max_match_distance_m to a third of it.
        radius = settings.max_match_distance_m * max(1 / 3, 1 - iteration / 10)
        moved = source @ transform[:3, :3].T + transform[:3, 3]
        distance, index = target_tree.query(moved, distance_upper_bound=radius)
        keep = np.flatnonzero(np.isfinite(distance))
        if len(keep) < 30:
            break
        keep = keep[distance[keep] <= np.quantile(distance[keep], settings.trim_fraction)]
        p, q, n = moved[keep], target[index[keep]], target_normals[index[keep]]
        design = np.hstack([np.cross(p, n), n])
        step_vector = np.linalg.lstsq(design, np.einsum('ij,ij->i', q - p, n), rcond=None)[0]
        step = np.eye(4)
        step[:3, :3] = small_rotation(step_vector[:3])
        step[:3, 3] = step_vector[3:]
        transform = step @ transform
        rms, matched = float(np.sqrt(np.mean(distance[keep] ** 2))), len(keep)
        if np.linalg.norm(step_vector[3:]) < settings.tolerance_m:
            break
    return transform, matched, rms


class LidarOdometry:
    """Feed scans in order; each call after the first returns the motion since the last."""

    def __init__(self, settings=IcpSettings()):
        self.settings = settings
        self._previous = None   # (points, tree, normals, stamp_s) of the last scan

    def add_scan(self, scan, stamp_s):
        points = preprocess(scan, self.settings)
        tree = cKDTree(points)
        previous = self._previous
        self._previous = (points, tree, surface_normals(points, tree), stamp_s)
        if previous is None:
            return None
        target, target_tree, target_normals, previous_stamp = previous
        dt = stamp_s - previous_stamp
        if dt <= 0:
            raise ValueError(f'scan stamps must increase: {previous_stamp} then {stamp_s}')
        initial = coarse_forward_guess(points, target_tree, self.settings)
        transform, matched, rms = register(points, target, target_tree, target_normals,
                                           initial, self.settings)
        return ScanMotion(transform=transform, dt_s=dt, matched_points=matched, rms_m=rms)


def ego_motion(scans, stamps_s, settings=IcpSettings()):
    """Motions between consecutive scans of a sequence (len(scans) - 1 of them)."""
    odometry = LidarOdometry(settings)
    motions = [odometry.add_scan(scan, stamp) for scan, stamp in zip(scans, stamps_s)]
    return motions[1:]
