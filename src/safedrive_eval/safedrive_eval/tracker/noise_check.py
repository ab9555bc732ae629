# SPDX-License-Identifier: Apache-2.0
"""Is the tracker's measurement noise calibrated on real ranged boxes?

For every ranged KITTI label box (status OK or truncated at the side, nearer than 50 m) the
error of the measurement against the labelled near face is split along and across the
camera's line of sight, and set against the tracker's own 1-sigma in that direction
(safedrive_tracker.core.measurement_noise, the R its Kalman update uses). A calibrated
model gives a normalised RMS near 1; far above 1 the gate rejects real objects and tracks
split. Reported for all measurements and for those whose lateral sigma the tracker raises
(reported lateral sigma below the depth error's share of y: the floor across the line of
sight applies).

    safedrive-eval-tracker-noise --kitti-tracking DIR [--sequences 0000 0002 ...]
"""
import argparse
import sys

import numpy as np
from safedrive_common.kitti import CAMERA_TO_BUMPER_M, tracking_sequences
from safedrive_common.scenarios import STATUS_OK, STATUS_TRUNCATED_SIDE
from safedrive_eval.tracker import kitti_tracking
from safedrive_tracker.core import measurement_noise, TrackerConfig

MAX_RANGE_M = 50.0
CAMERA_XY_M = (-CAMERA_TO_BUMPER_M, 0.0)


def line_of_sight_errors(folder, names=None, config=None):
    """(N, 5) array: error along, model sigma along, error across, model sigma across the
    line of sight [m], and 1.0 where the tracker raised the reported lateral sigma."""
    config = config or TrackerConfig()
    mount, ranging_config = kitti_tracking.ranging_setup()
    rows = []
    for sequence in tracking_sequences(folder, names):
        data = kitti_tracking.load_sequence(sequence, mount, ranging_config.max_range_m)
        frames = kitti_tracking.measurements(data, 'ranged', ranging_config)
        for objects, measured in zip(data.frames, frames):
            pairs = [(o, m) for o, m in zip(objects, measured)
                     if m.status in (STATUS_OK, STATUS_TRUNCATED_SIDE)
                     and np.isfinite(m.longitudinal_m) and m.longitudinal_std_m > 0
                     and o.face_xy[0] < MAX_RANGE_M]
            if pairs:
                rows.extend(_rows(config, pairs))
    return np.array(rows, float).reshape(-1, 5)


def _rows(config, pairs):
    std, cov = measurement_noise(config, [m for _, m in pairs], CAMERA_XY_M)
    for (truth, m), sigma, xy_cov in zip(pairs, std, cov):
        sight = np.array([m.longitudinal_m - CAMERA_XY_M[0], m.lateral_m - CAMERA_XY_M[1]])
        along = sight / np.linalg.norm(sight)
        across = np.array([-along[1], along[0]])
        error = np.array([m.longitudinal_m - truth.face_xy[0], m.lateral_m - truth.face_xy[1]])
        noise = np.array([[sigma[0] ** 2, xy_cov], [xy_cov, sigma[1] ** 2]])
        depth_share_m = abs(along[1] / along[0]) * m.longitudinal_std_m
        yield (error @ along, np.sqrt(along @ noise @ along),
               error @ across, np.sqrt(across @ noise @ across),
               float(m.lateral_std_m < depth_share_m))


def _robust_sigma(values):
    return 1.4826 * float(np.median(np.abs(values - np.median(values))))


def summary_lines(rows):
    lines = [f'{"measurements":<48}{"n":>6}{"RMS err m":>11}{"median sigma m":>16}'
             f'{"z RMS":>8}{"z robust":>10}']
    for label, keep in (('all', np.ones(len(rows), bool)),
                        ('lateral sigma raised', rows[:, 4] > 0)):
        for direction, column in (('along', 0), ('across', 2)):
            if not keep.any():
                continue
            error, sigma = rows[keep, column], rows[keep, column + 1]
            z = error / sigma
            lines.append(f'{label + ", " + direction + " the line of sight":<48}'
                         f'{int(keep.sum()):>6}{np.sqrt(np.mean(error ** 2)):>11.3f}'
                         f'{np.median(sigma):>16.3f}{np.sqrt(np.mean(z ** 2)):>8.2f}'
                         f'{_robust_sigma(z):>10.2f}')
    return lines


def main(argv=None):
    parser = argparse.ArgumentParser(prog='safedrive-eval-tracker-noise',
                                     description=__doc__.split('\n\n')[0])
    parser.add_argument('--kitti-tracking', required=True,
                        help='folder with label_02/ and calib/ (KITTI tracking layout)')
    parser.add_argument('--sequences', nargs='*', default=None,
                        help='sequence names (default: every one in the folder)')
    args = parser.parse_args(argv)
    try:
        rows = line_of_sight_errors(args.kitti_tracking, args.sequences)
    except (OSError, ValueError) as error:
        print(f'safedrive-eval-tracker-noise: {error}', file=sys.stderr)
        return 2
    if not len(rows):
        print(f'safedrive-eval-tracker-noise: no ranged measurement in {args.kitti_tracking}',
              file=sys.stderr)
        return 2
    print('\n'.join([f'Tracker measurement noise against ranged KITTI label boxes in '
                     f'{args.kitti_tracking} (nearer than {MAX_RANGE_M:.0f} m)']
                    + summary_lines(rows)))
    return 0


if __name__ == '__main__':
    sys.exit(main())
