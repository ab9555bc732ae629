# SPDX-License-Identifier: Apache-2.0
"""Measuring ranging against ground truth: truth from 3D boxes, matching, error tables, plot.

Ground truth is taken the way ranging measures: the centre of the 3D box's face nearest
the bumper (longitudinal = its vehicle x, lateral = its vehicle y). Comparing the box's
bottom edge with the box centre instead (as the paper did) adds half the object's length
to the error of every car seen from behind.
"""
from dataclasses import dataclass

import numpy as np

# Classes that may match each other: a detector's person box on a bike rider is still the
# right object for a Cyclist label, a "Truck" detection of a van the right vehicle.
CLASS_FAMILIES = {'Car': 'vehicle', 'Van': 'vehicle', 'Truck': 'vehicle', 'Tram': 'vehicle',
                  'Misc': 'vehicle', 'Pedestrian': 'person', 'Person_sitting': 'person',
                  'Cyclist': 'person'}

BANDS_M = ((0.0, 10.0), (10.0, 30.0), (30.0, 50.0))
# Paper (Starna & Guercio), Table 5 and its text: longitudinal RMSE limits per band, and
# the best lateral RMSE it reported. These are targets printed beside our numbers.
PAPER_LONGITUDINAL_RMSE_M = {(0.0, 10.0): 0.9, (10.0, 30.0): 1.9, (30.0, 50.0): 3.7}
PAPER_LATERAL_RMSE_M = 0.2


@dataclass
class TruthObject:
    """One labelled object, in the vehicle frame (metres)."""

    class_name: str
    longitudinal_m: float   # x of the nearest face's centre
    lateral_m: float        # y of the nearest face's centre
    box: tuple              # (x1, y1, x2, y2) image box (label box or projected 3D box)
    truncated: float = 0.0
    occluded: int = 0


def footprint_corners(center_xy, length_m, width_m, yaw_rad):
    """(4, 2) corners of a box footprint in the plane of center_xy, counter-clockwise."""
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    half = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) * [length_m / 2, width_m / 2]
    return np.asarray(center_xy, float) + half @ np.array([[c, s], [-s, c]])


def nearest_face_center(corners_xy):
    """Centre of the footprint edge (face) nearest the origin (the bumper's middle)."""
    centers = (corners_xy + np.roll(corners_xy, -1, axis=0)) / 2
    return centers[np.argmin(np.hypot(centers[:, 0], centers[:, 1]))]


def kitti_label_truth(label, camera):
    """TruthObject from a KITTI label_2 line, moved into the vehicle frame of `camera`.

    The label's (x, y, z) is the bottom centre in the reference (rectified cam 0) frame,
    rotation_y its yaw about the camera's y axis (0: facing along camera x).
    """
    height_m, width_m, length_m = label.dimensions
    x, y, z = label.location
    # The box's length axis is camera x turned by ry about camera y: (cos ry, 0, -sin ry).
    # Moving the centre and a point ahead of it gives the yaw in the vehicle frame.
    ry = label.rotation_y
    heading_ref = np.array([np.cos(ry), 0.0, -np.sin(ry)])
    points_ref = np.array([[x, y, z], [x + heading_ref[0], y, z + heading_ref[2]]])
    center, ahead = camera.reference_to_vehicle(points_ref)
    yaw = np.arctan2(ahead[1] - center[1], ahead[0] - center[0])
    corners = footprint_corners(center[:2], length_m, width_m, yaw)
    face = nearest_face_center(corners)
    return TruthObject(label.type, float(face[0]), float(face[1]), tuple(label.box),
                       float(label.truncated), int(label.occluded))


def projected_box(camera, center_xyz, length_m, width_m, height_m, yaw_rad):
    """Image box (x1, y1, x2, y2) of a 3D box in the vehicle frame; None when behind."""
    corners = footprint_corners(center_xyz[:2], length_m, width_m, yaw_rad)
    bottom = np.column_stack([corners, np.full(4, center_xyz[2])])
    top = bottom + [0.0, 0.0, height_m]
    pixels = camera.project_vehicle(np.vstack([bottom, top]))
    if np.any(np.isnan(pixels)):
        return None
    return (*pixels.min(axis=0), *pixels.max(axis=0))


def iou(box_a, boxes_b):
    """IoU of one (x1, y1, x2, y2) box with each row of (M, 4) boxes."""
    boxes_b = np.asarray(boxes_b, float).reshape(-1, 4)
    ix = np.clip(np.minimum(box_a[2], boxes_b[:, 2]) - np.maximum(box_a[0], boxes_b[:, 0]),
                 0, None)
    iy = np.clip(np.minimum(box_a[3], boxes_b[:, 3]) - np.maximum(box_a[1], boxes_b[:, 1]),
                 0, None)
    inter = ix * iy
    area_a = (box_a[2] - box_a[0]) * (box_a[3] - box_a[1])
    area_b = (boxes_b[:, 2] - boxes_b[:, 0]) * (boxes_b[:, 3] - boxes_b[:, 1])
    with np.errstate(divide='ignore', invalid='ignore'):
        return np.where(inter > 0, inter / (area_a + area_b - inter), 0.0)


def match(detection_boxes, detection_classes, truth_boxes, truth_classes, min_iou=0.5):
    """Greedy one-to-one matching by IoU (best pairs first), same class family only.

    Returns [(detection index, truth index, iou)].
    """
    pairs = []
    for d, (box, name) in enumerate(zip(detection_boxes, detection_classes)):
        if not len(truth_boxes):
            break
        overlaps = iou(np.asarray(box, float), truth_boxes)
        for t, overlap in enumerate(overlaps):
            same_family = CLASS_FAMILIES.get(name, name) == \
                CLASS_FAMILIES.get(truth_classes[t], truth_classes[t])
            if overlap >= min_iou and same_family:
                pairs.append((overlap, d, t))
    used_d, used_t, matches = set(), set(), []
    for overlap, d, t in sorted(pairs, reverse=True):
        if d not in used_d and t not in used_t:
            used_d.add(d)
            used_t.add(t)
            matches.append((d, t, float(overlap)))
    return sorted(matches)


@dataclass
class ErrorRecord:
    """One matched object: estimate minus truth."""

    source: str             # frame name
    class_name: str         # truth class
    truth_longitudinal_m: float
    truth_lateral_m: float
    longitudinal_error_m: float
    lateral_error_m: float
    status: int
    truncated: float = 0.0


def band_label(band):
    low, high = band
    return f'<{high:g} m' if low == 0 else f'{low:g}-{high:g} m'


def summarise(records, bands=BANDS_M):
    """Rows (class, band, n, long RMSE, long bias, lat RMSE, lat bias) for all classes
    together and each class, per band and over all bands."""
    max_m = max(high for _, high in bands)
    groups = [('all', records)] + [
        (name, [r for r in records if r.class_name == name])
        for name in sorted({r.class_name for r in records})]
    rows = []
    for name, group in groups:
        for band in list(bands) + [(0.0, max_m, 'all')]:
            low, high = band[:2]
            label = f'all <{high:g} m' if len(band) == 3 else band_label(band)
            selected = [r for r in group if low <= r.truth_longitudinal_m < high]
            rows.append((name, label, *error_stats(selected)))
    return rows


def error_stats(records):
    """(n, longitudinal RMSE, bias, lateral RMSE, bias); NaN for an empty list."""
    if not records:
        return (0, np.nan, np.nan, np.nan, np.nan)
    lon = np.array([r.longitudinal_error_m for r in records])
    lat = np.array([r.lateral_error_m for r in records])
    return (len(records), float(np.sqrt(np.mean(lon ** 2))), float(np.mean(lon)),
            float(np.sqrt(np.mean(lat ** 2))), float(np.mean(lat)))


def near_lane_lateral(records, max_lateral_m=5.0):
    """(n, lateral RMSE, bias) of objects with |true lateral| < max_lateral_m: the danger
    and attention zones, where the paper's objects were."""
    selected = [r for r in records if abs(r.truth_lateral_m) < max_lateral_m]
    n, _, _, lat_rmse, lat_bias = error_stats(selected)
    return n, lat_rmse, lat_bias


def paper_limit(label):
    for band, limit in PAPER_LONGITUDINAL_RMSE_M.items():
        if label == band_label(band):
            return limit
    return None


def format_table(rows):
    """The error table as text, with the paper's longitudinal limit where it has one."""
    header = (f'{"class":<12}{"band":<12}{"n":>4}{"long RMSE":>11}{"long bias":>11}'
              f'{"lat RMSE":>10}{"lat bias":>10}{"paper long RMSE":>17}')
    lines = [header, '-' * len(header)]
    for name, label, n, lon_rmse, lon_bias, lat_rmse, lat_bias in rows:
        limit = paper_limit(label) if name == 'all' else None
        verdict = '' if limit is None or n == 0 else \
            f'< {limit:.1f} {"yes" if lon_rmse < limit else "NO"}'
        lines.append(f'{name:<12}{label:<12}{n:>4}{lon_rmse:>11.2f}{lon_bias:>11.2f}'
                     f'{lat_rmse:>10.2f}{lat_bias:>10.2f}{verdict:>17}')
    return '\n'.join(lines)


def plot_errors(records, path, title):
    """Error against true distance, longitudinal and lateral, one colour per class."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for name in sorted({r.class_name for r in records}):
        group = [r for r in records if r.class_name == name]
        distance = [r.truth_longitudinal_m for r in group]
        axes[0].scatter(distance, [r.longitudinal_error_m for r in group], label=name, s=22)
        axes[1].scatter(distance, [r.lateral_error_m for r in group], label=name, s=22)
    for axis, what in zip(axes, ('longitudinal', 'lateral')):
        axis.axhline(0.0, color='grey', linewidth=0.8)
        for _, high in BANDS_M[:-1]:
            axis.axvline(high, color='grey', linestyle=':', linewidth=0.8)
        axis.set_xlabel('true longitudinal distance from the bumper [m]')
        axis.set_ylabel(f'{what} error (estimate - truth) [m]')
        axis.grid(alpha=0.3)
    axes[0].legend()
    figure.suptitle(title)
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)
