# SPDX-License-Identifier: Apache-2.0
"""Ranging the label boxes of KITTI tracking sequences, and the tables of its errors.

Every labelled object (not DontCare) of every frame is ranged with the core from its label
box, the way a perfect detector would report it; the truth is the centre of the label's 3D
box face nearest the bumper (evaluation.kitti_label_truth). Nothing is left out: truncated,
occluded and cut-off objects count, and an object the core cannot range (NaN) counts as
more than 2 m off.

Rows are kept as one dict of numpy columns (`columns`), so that the tables, the CSV and
the fitting of priors (priors.py) all read the same numbers.
"""
import csv

import numpy as np

from safedrive_ranging import evaluation
from safedrive_ranging.camera_model import CameraModel
from safedrive_ranging.ranging import range_boxes, STATUS_NAMES

BANDS_M = ((0.0, 10.0), (10.0, 20.0), (20.0, 30.0), (30.0, 40.0), (40.0, 50.0))
# The targets of issue 12 (label boxes): longitudinal RMSE and share more than 2 m off.
TARGET_RMSE_M = (0.6, 0.9, 1.6, 2.5, 3.5)
TARGET_SHARE_OFF = (0.03, 0.05, 0.15, 0.30, 0.45)
TARGET_NEAR_LATERAL_RMSE_M = 0.3
TARGET_COVERAGE_1 = (0.60, 0.76)
TARGET_COVERAGE_2 = (0.90, 0.98)
OFF_M = 2.0
NEAR_LANE_M = 5.0

# Image sizes of the KITTI recording days by their P_rect_02 focal length (the tracking
# calib files carry no size): 2011_09_26, _28, _29, _30 and 2011_10_03.
KITTI_DAY_SIZES = {721.5377: (1242, 375), 707.0493: (1224, 370), 718.3351: (1238, 374),
                   707.0912: (1226, 370), 718.856: (1241, 376)}

CSV_COLUMNS = ('sequence', 'frame', 'track_id', 'class_name', 'truncated', 'occluded',
               'status', 'cues_used', 'est_longitudinal_m', 'est_lateral_m',
               'longitudinal_std_m', 'lateral_std_m', 'est_width_m',
               'truth_longitudinal_m', 'truth_lateral_m', 'truth_height_m', 'truth_width_m',
               'truth_length_m', 'x1', 'y1', 'x2', 'y2')


def image_size_of(calibration, labels):
    """(width, height) of a sequence's images: the KITTI day's size when P2 is a known
    day's, otherwise the smallest size that holds every label box (boxes are clipped to
    the image, so their extremes are its last row and column)."""
    fx = round(float(calibration.P2[0, 0]), 4)
    for focal, size in KITTI_DAY_SIZES.items():
        if abs(fx - focal) < 1e-3:
            return size
    boxes = np.array([tl.label.box for tl in labels if tl.label.type != 'DontCare'])
    if not len(boxes):
        raise ValueError('cannot tell the image size: unknown calibration and no labels')
    return int(np.ceil(boxes[:, 2].max())) + 1, int(np.ceil(boxes[:, 3].max())) + 1


def range_sequence(sequence, mount, config, image_size=None, frame_ranger=None):
    """Columns (see CSV_COLUMNS) of every labelled object of one TrackingSequence.

    `frame_ranger(camera, boxes, classes)` ranges one frame (default: range_boxes with
    `config`); a stateful ranger (pitch estimation) sees the frames in order.
    """
    size = image_size or image_size_of(sequence.calibration, sequence.labels)
    camera = CameraModel(sequence.calibration.P2, mount, size)
    if frame_ranger is None:
        def frame_ranger(camera, boxes, classes):
            return range_boxes(camera, boxes, classes, config)
    rows = {name: [] for name in CSV_COLUMNS}
    for frame, labels in sequence.frames().items():
        labels = [tl for tl in labels if tl.label.type != 'DontCare']
        boxes = np.array([tl.label.box for tl in labels], float).reshape(-1, 4)
        classes = [tl.label.type for tl in labels]
        result = frame_ranger(camera, boxes, classes)
        for i, tl in enumerate(labels):
            truth = evaluation.kitti_label_truth(tl.label, camera)
            h, w, length = tl.label.dimensions
            values = (sequence.name, frame, tl.track_id, tl.label.type, tl.label.truncated,
                      tl.label.occluded, int(result.status[i]), int(result.cues_used[i]),
                      result.longitudinal_m[i], result.lateral_m[i],
                      result.longitudinal_std_m[i], result.lateral_std_m[i],
                      result.width_m[i], truth.longitudinal_m, truth.lateral_m, h, w, length,
                      *tl.label.box)
            for name, value in zip(CSV_COLUMNS, values):
                rows[name].append(value)
    return rows


def concatenate(parts):
    """One columns dict from several (numpy arrays)."""
    columns = {name: [] for name in CSV_COLUMNS}
    for part in parts:
        for name in CSV_COLUMNS:
            columns[name] += list(part[name])
    out = {name: np.asarray(values) for name, values in columns.items()}
    for name in CSV_COLUMNS[8:]:
        out[name] = out[name].astype(float)
    out['family'] = np.array([evaluation.CLASS_FAMILIES.get(c, 'other')
                              for c in out['class_name']], dtype=object)
    return out


def write_csv(columns, path):
    with open(path, 'w', newline='') as stream:
        writer = csv.writer(stream)
        writer.writerow(CSV_COLUMNS)
        for i in range(len(columns['frame'])):
            writer.writerow([_csv_value(columns[name][i]) for name in CSV_COLUMNS])


def _csv_value(value):
    if isinstance(value, (float, np.floating)):
        return f'{value:.4f}'
    return value


def band_stats(columns, mask):
    """Error statistics of the rows in `mask` (one table line)."""
    lon_err = columns['est_longitudinal_m'][mask] - columns['truth_longitudinal_m'][mask]
    lat_err = columns['est_lateral_m'][mask] - columns['truth_lateral_m'][mask]
    ranged = np.isfinite(lon_err)
    near = ranged & (np.abs(columns['truth_lateral_m'][mask]) < NEAR_LANE_M)
    std = columns['longitudinal_std_m'][mask]
    with np.errstate(invalid='ignore', divide='ignore'):
        z = np.abs(lon_err) / std
        z_lat = np.abs(lat_err) / columns['lateral_std_m'][mask]
    has_sigma = ranged & np.isfinite(std) & (std > 0)
    n = int(mask.sum())

    def rms(values):
        return float(np.sqrt(np.mean(values ** 2))) if len(values) else np.nan

    def share(values):
        return float(np.mean(values)) if len(values) else np.nan
    return {
        'n': n, 'ranged': int(ranged.sum()),
        'rmse': rms(lon_err[ranged]),
        'bias': float(np.mean(lon_err[ranged])) if ranged.any() else np.nan,
        'off': share(~ranged | (np.abs(np.nan_to_num(lon_err, nan=np.inf)) > OFF_M)),
        'lat_rmse': rms(lat_err[ranged]), 'lat_near_rmse': rms(lat_err[near]),
        'n_near': int(near.sum()),
        'cov1': share(z[has_sigma] <= 1), 'cov2': share(z[has_sigma] <= 2),
        'lat_cov1': share(z_lat[has_sigma] <= 1), 'lat_cov2': share(z_lat[has_sigma] <= 2),
        'median_std': float(np.median(std[has_sigma])) if has_sigma.any() else np.nan,
        'median_lat_std': float(np.median(columns['lateral_std_m'][mask][has_sigma]))
        if has_sigma.any() else np.nan,
    }


def band_masks(columns, max_m=BANDS_M[-1][1]):
    """[(label, mask)] per band and the total; the first band takes the objects whose near
    face is already beside or behind the bumper (truth < 0 m) too."""
    truth = columns['truth_longitudinal_m']
    out = []
    for low, high in BANDS_M:
        low_m = -np.inf if low == 0 else low
        out.append((f'{low:g}-{high:g} m', (truth >= low_m) & (truth < high)))
    out.append((f'all <{max_m:g} m', truth < max_m))
    return out


def _verdict(value, limit, fmt):
    if not np.isfinite(value):
        return f'{"-":>6}'
    return fmt.format(value) + ('' if limit is None else (' ' if value < limit else '!'))


def format_tables(columns, title):
    """The text report: band table, per class family, statuses, sigma coverage."""
    lines = [title, '', 'Longitudinal (estimate - truth), label boxes, every labelled object '
             '(truncated, occluded, cut-off included); ! = misses the issue-12 target',
             f'{"band":<11}{"n":>6}{"ranged":>7}{"RMSE m":>9}{"bias m":>8}{">2m off":>9}'
             f'{"lat RMSE":>9}{"lat |y|<5":>10}{"n |y|<5":>8}'
             f'{"cov1":>6}{"cov2":>6}{"med sigma":>10}{"lat cov1":>9}{"lat cov2":>9}']
    for k, (label, mask) in enumerate(band_masks(columns)):
        s = band_stats(columns, mask)
        rmse_target = TARGET_RMSE_M[k] if k < len(BANDS_M) else None
        off_target = TARGET_SHARE_OFF[k] if k < len(BANDS_M) else None
        lines.append(
            f'{label:<11}{s["n"]:>6}{s["ranged"]:>7}'
            f'{_verdict(s["rmse"], rmse_target, "{:8.2f}"):>9}{s["bias"]:>8.2f}'
            f'{_verdict(100 * s["off"], None if off_target is None else 100 * off_target, "{:7.1f}%"):>9}'  # noqa: E501
            f'{s["lat_rmse"]:>9.2f}'
            f'{_verdict(s["lat_near_rmse"], TARGET_NEAR_LATERAL_RMSE_M, "{:8.2f}"):>10}'
            f'{s["n_near"]:>8}{_coverage(s["cov1"], TARGET_COVERAGE_1):>6}'
            f'{_coverage(s["cov2"], TARGET_COVERAGE_2):>6}{s["median_std"]:>10.2f}'
            f'{_coverage(s["lat_cov1"], TARGET_COVERAGE_1):>9}'
            f'{_coverage(s["lat_cov2"], TARGET_COVERAGE_2):>9}')
    lines += ['', 'Per class family (longitudinal RMSE m / >2 m off % / n per band)',
              f'{"family":<10}' + ''.join(f'{label:>22}' for label, _ in band_masks(columns))]
    for family in sorted(set(columns['family'])):
        cells = []
        for label, mask in band_masks(columns):
            s = band_stats(columns, mask & (columns['family'] == family))
            cells.append(f'{s["rmse"]:6.2f} / {100 * s["off"]:4.0f} / {s["n"]:5d}'
                         if s['n'] else f'{"-":>20}')
        lines.append(f'{family:<10}' + ''.join(f'{c:>22}' for c in cells))
    lines += ['', 'Per status (longitudinal RMSE m / >2 m off % / n per band)',
              f'{"status":<18}' + ''.join(f'{label:>22}' for label, _ in band_masks(columns))]
    for status in sorted(set(columns['status'])):
        cells = []
        for label, mask in band_masks(columns):
            s = band_stats(columns, mask & (columns['status'] == status))
            cells.append(f'{s["rmse"]:6.2f} / {100 * s["off"]:4.0f} / {s["n"]:5d}'
                         if s['n'] else f'{"-":>20}')
        lines.append(f'{STATUS_NAMES.get(int(status), status):<18}'
                     + ''.join(f'{c:>22}' for c in cells))
    lines.append('')
    lines.append('cov1 / cov2: share of ranged objects within 1 / 2 sigma (target 60-76 % / '
                 '90-98 %, ! = outside); med sigma: median longitudinal sigma [m]')
    return '\n'.join(lines)


def _coverage(value, target):
    if not np.isfinite(value):
        return '-'
    inside = target[0] <= value <= target[1]
    return f'{100 * value:.0f}' + ('' if inside else '!')


def plot(columns, path, title):
    """Error against true distance (like the paper's Fig. 10), longitudinal and lateral."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    truth = columns['truth_longitudinal_m']
    figure, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for family in sorted(set(columns['family'])):
        m = (columns['family'] == family) & (truth < 50)
        for axis, what in zip(axes, ('longitudinal', 'lateral')):
            error = columns[f'est_{what}_m'][m] - columns[f'truth_{what}_m'][m]
            axis.scatter(truth[m], error, s=3, alpha=0.3, label=family)
    for axis, what in zip(axes, ('longitudinal', 'lateral')):
        axis.axhline(0.0, color='grey', linewidth=0.8)
        axis.set_xlabel('true longitudinal distance from the bumper [m]')
        axis.set_ylabel(f'{what} error (estimate - truth) [m]')
        axis.set_ylim(-10, 10) if what == 'longitudinal' else axis.set_ylim(-4, 4)
        axis.grid(alpha=0.3)
    axes[0].legend()
    figure.suptitle(title, fontsize=8)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)
