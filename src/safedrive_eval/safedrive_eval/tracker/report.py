# SPDX-License-Identifier: Apache-2.0
"""safedrive-eval-tracker: both methods on real KITTI tracks or the synthetic scenarios.

With --kitti-tracking FOLDER (any folder in the KITTI tracking layout: label_02/, calib/)
the tracker is judged on the real labelled tracks (kitti_tracking.py): per sequence and in
total, two inputs (true near-face positions, label boxes ranged by the ranging core).
Without it, the synthetic suite: Monte Carlo over noise seeds, each seed draws one set of
noisy measurements of a scenario, and both methods track exactly the same measurements
(unit-level evidence, synthetic data). Optionally also the lead-car check on a KITTI raw
drive (kitti_check.py).
"""
import argparse
from pathlib import Path
import sys

from safedrive_common.kitti import KittiFormatError
from safedrive_common.scenarios import NoiseModel, TRACKER_SCENARIOS
from safedrive_eval.tracker.kitti_tracking import INPUTS
from safedrive_tracker.core import METHODS
from safedrive_tracker.evaluation import compare

COLUMNS = ('scenario', 'method', 'truth', 'TP', 'FN', 'FP', 'id_sw', 'frag', 'ids/obj',
           'MOTA', 'vx_rmse', 'vy_rmse')

LEGEND = ('truth: object-frames seen; FN includes the frames before a kalman track is '
          'confirmed (tentative tracks are not results); id_sw: id switches; frag: tracks '
          'resumed after a loss; ids/obj: distinct ids per object and run; vx/vy_rmse: '
          'relative velocity error [m/s] (see evaluation.py)')


def comparison_rows(results):
    rows = []
    for (name, method), total in results.items():
        vx, vy = total.velocity_rmse_mps()
        rows.append((name, method, total.truth, total.true_positives, total.misses,
                     total.false_positives, total.id_switches, total.fragmentations,
                     f'{total.track_ids / max(total.objects, 1):.2f}', f'{total.mota:.3f}',
                     f'{vx:.2f}', f'{vy:.2f}'))
    return rows


def format_table(columns, rows):
    widths = [max(len(str(c)), *(len(str(r[i])) for r in rows)) for i, c in enumerate(columns)]
    lines = ['  '.join(str(c).ljust(w) for c, w in zip(columns, widths))]
    lines.append('  '.join('-' * w for w in widths))
    lines += ['  '.join(str(v).ljust(w) for v, w in zip(row, widths)) for row in rows]
    return '\n'.join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seeds', type=int, default=50, help='noise draws per scenario')
    parser.add_argument('--first-seed', type=int, default=1000,
                        help='first seed (the tests use 0-19; the report other seeds)')
    parser.add_argument('--miss-probability', type=float, default=NoiseModel.miss_probability)
    parser.add_argument('--kitti-drive', type=Path, default=None,
                        help='KITTI raw drive folder for the real-data check, e.g. '
                        '../shared/kitti/raw/2011_09_26/2011_09_26_drive_0052_sync')
    parser.add_argument('--cache', type=Path, default=Path('.cache/tracker'),
                        help='folder for cached per-frame detections of the drive')
    parser.add_argument('--out', type=Path, default=None, help='also write the table here')
    parser.add_argument('--kitti-tracking', type=Path, default=None,
                        help='KITTI tracking folder (label_02/, calib/), e.g. '
                        '../shared/kitti/tracking/training: real tracks instead of the '
                        'synthetic scenarios')
    parser.add_argument('--sequences', nargs='+', default=None,
                        help='sequences of --kitti-tracking (default: all), e.g. 0000 0004')
    parser.add_argument('--methods', nargs='+', default=['kalman', 'euclidean'],
                        choices=METHODS)
    parser.add_argument('--inputs', nargs='+', default=list(INPUTS), choices=INPUTS)
    parser.add_argument('--tracks-csv', type=Path, default=None,
                        help='--kitti-tracking: write every published track per frame here')
    parser.add_argument('--totals-only', action='store_true',
                        help='--kitti-tracking: print only the rows over all sequences')
    args = parser.parse_args(argv)
    if args.kitti_tracking is not None:
        return kitti_tracking_main(args)

    seeds = range(args.first_seed, args.first_seed + args.seeds)
    noise = NoiseModel(miss_probability=args.miss_probability)
    results = compare(TRACKER_SCENARIOS, seeds=seeds, noise=noise)
    text = (f'Tracker on synthetic scenarios: {args.seeds} noise draws each (seeds '
            f'{seeds.start}-{seeds.stop - 1}), 10 Hz, miss probability '
            f'{noise.miss_probability}, longitudinal noise {noise.longitudinal_std_per_m2}'
            ' * d^2, lateral 0.1-0.2 m\n' + format_table(COLUMNS, comparison_rows(results))
            + '\n' + LEGEND)
    if args.kitti_drive is not None:
        from safedrive_eval.tracker.kitti_check import lead_car_report
        text += '\n\n' + lead_car_report(args.kitti_drive, args.cache)
    print(text)
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text + '\n')
    return 0


def kitti_tracking_main(args):
    from safedrive_eval.tracker import kitti_tracking

    stream = None
    try:
        writer = None
        if args.tracks_csv is not None:
            args.tracks_csv.parent.mkdir(parents=True, exist_ok=True)
            stream = args.tracks_csv.open('w', newline='')
            writer = kitti_tracking.csv_tracks_writer(stream)
        summaries = kitti_tracking.evaluate(args.kitti_tracking, args.sequences,
                                            methods=args.methods, inputs=args.inputs,
                                            tracks_writer=writer)
    except KittiFormatError as error:
        print(f'safedrive-eval-tracker: {error}', file=sys.stderr)
        return 2
    finally:
        if stream is not None:
            stream.close()
    names = sorted({s.name for s in summaries} - {'all'})
    if args.totals_only:
        summaries = [s for s in summaries if s.name == 'all']
    text = (f'Tracker on KITTI tracking labels in {args.kitti_tracking} (sequences '
            f'{" ".join(names)}), 10 Hz\n'
            + format_table(kitti_tracking.COLUMNS, kitti_tracking.table_rows(summaries))
            + '\n' + kitti_tracking.LEGEND)
    print(text)
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text + '\n')
    return 0


if __name__ == '__main__':
    sys.exit(main())
