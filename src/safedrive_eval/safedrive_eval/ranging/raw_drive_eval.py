# SPDX-License-Identifier: Apache-2.0
"""Detector boxes of a KITTI raw drive ranged and compared with the lidar (lidar_truth.py).

Detections come from safedrive_eval.tracker.kitti_check.detect_drive (the project's detector,
cached as JSON); frames are ranged in order with the per-frame pitch estimate. Reports the
lead car (nearest Car spanning the principal column, by the lidar) frame by frame, and the
error over every detection the lidar gives a truth for.
"""
from pathlib import Path

import numpy as np

from safedrive_eval.ranging.lidar_truth import box_truth, lead_index, RawDrive
from safedrive_ranging.camera_model import CameraModel
from safedrive_ranging.pitch import HorizonEstimator
from safedrive_ranging.ranging import STATUS_NAMES


def evaluate_drive(drive_dir, mount, config, estimate_pitch=True, correlation_s=1.0,
                   cache_dir=None, detections=None):
    """(report text, rows): rows (frame, is_lead, status, est x, sigma, truth x, est y,
    truth y) for every detection with a lidar truth."""
    from safedrive_eval.tracker.kitti_check import detect_drive

    drive = RawDrive(drive_dir)
    if detections is None:
        detections = detect_drive(drive_dir, cache_dir)
    calibration = drive.calibration
    camera = CameraModel(calibration.P_rect, mount, (calibration.width, calibration.height))
    estimator = HorizonEstimator(config, correlation_s, enabled=estimate_pitch)
    lines = [f'{Path(drive_dir).name}: detector boxes vs lidar, lead car per frame',
             'frame  box_bottom_gap_px  status          lidar_x  est_x  sigma  error  '
             'lidar_y  est_y']
    rows = []
    for frame, boxes in enumerate(detections):
        corners = np.array([[b.x1, b.y1, b.x2, b.y2] for b in boxes], float).reshape(-1, 4)
        names = [b.class_name for b in boxes]
        result, _ = estimator.range_frame(camera, corners, names, stamp_s=None)
        truth = box_truth(camera, drive.points_reference(frame), corners)
        lead = lead_index(corners, names, calibration.P_rect[0, 2], truth[:, 0])
        for i in np.where(np.isfinite(truth[:, 0]))[0]:
            rows.append((frame, i == lead, int(result.status[i]), result.longitudinal_m[i],
                         result.longitudinal_std_m[i], truth[i, 0], result.lateral_m[i],
                         truth[i, 1]))
        if lead is None:
            lines.append(f'{frame:5d}  no lead car')
            continue
        gap = calibration.height - 1 - corners[lead, 3]
        lines.append(
            f'{frame:5d}  {gap:17.1f}  {STATUS_NAMES[int(result.status[lead])]:<14}  '
            f'{truth[lead, 0]:7.2f}  {result.longitudinal_m[lead]:5.2f}  '
            f'{result.longitudinal_std_m[lead]:5.2f}  '
            f'{result.longitudinal_m[lead] - truth[lead, 0]:+5.2f}  {truth[lead, 1]:7.2f}  '
            f'{result.lateral_m[lead]:5.2f}')
    table = np.array([r[1:] for r in rows], float).reshape(-1, 7)
    lead_rows = table[table[:, 0] == 1]
    error = lead_rows[:, 2] - lead_rows[:, 4]
    if len(error):
        lines.append(f'lead car: {len(lead_rows)} frames, RMSE '
                     f'{np.sqrt(np.mean(error ** 2)):.3f} m, max |error| '
                     f'{np.abs(error).max():.2f} m, bias {error.mean():+.2f} m, within 1 sigma '
                     f'{np.mean(np.abs(error) <= lead_rows[:, 3]):.0%}')
    else:
        lines.append('lead car: none in any frame')
    for status in sorted(set(table[:, 1].astype(int))):
        mask = (table[:, 1] == status) & np.isfinite(table[:, 2])
        e = table[mask, 2] - table[mask, 4]
        if len(e):
            lines.append(f'all detections with lidar truth, {STATUS_NAMES[status]}: n={len(e)}, '
                         f'RMSE {np.sqrt(np.mean(e ** 2)):.2f} m, bias {e.mean():+.2f} m')
    return '\n'.join(lines), rows


def plot_lead(rows, path, title):
    """Lead car: ranging (with its 1-sigma band) and the lidar, frame by frame."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    lead = np.array([(r[0], r[3], r[4], r[5]) for r in rows if r[1]], float).reshape(-1, 4)
    figure, axis = plt.subplots(figsize=(8, 3.6))
    axis.plot(lead[:, 0], lead[:, 3], 'k.-', label='lidar (nearest cluster in the box)')
    axis.plot(lead[:, 0], lead[:, 1], 'C0.-', label='ranging')
    axis.fill_between(lead[:, 0], lead[:, 1] - lead[:, 2], lead[:, 1] + lead[:, 2],
                      color='C0', alpha=0.2, label='ranging 1 sigma')
    axis.set_xlabel('frame')
    axis.set_ylabel('lead car, near face from the bumper [m]')
    axis.grid(alpha=0.3)
    axis.legend()
    axis.set_title(title, fontsize=9)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)
