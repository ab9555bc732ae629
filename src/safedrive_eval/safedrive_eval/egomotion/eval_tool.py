# SPDX-License-Identifier: Apache-2.0
"""safedrive-eval-egomotion: camera ego speed against the references in ../shared.

- KITTI raw drive 0002 (10 frames, real timestamps) against oxts vf;
- the sample bag of drive 0052 (78 frames, nominal 0.1035 s stamps) against the
  lidar-odometry speed it carries on /vehicle/twist (velodyne ICP, derived, not measured).
Prints a markdown table, writes it to OUT/egomotion_eval.md and the speed-over-time plot
to OUT/egomotion_speed.png. The detector (safedrive_detect) masks road users as in the
graph unless --no-detector. This is 9 + 77 image pairs: a smoke test of the method on
real images, not a validation.
"""
import argparse
from pathlib import Path
import re
import sys

from safedrive_egomotion.settings import from_values, load_params_file, PARAMS_FILE
from safedrive_eval.egomotion import evaluation

DRIVE_0002 = Path('raw') / '2011_09_26' / '2011_09_26_drive_0002_sync'


def detector_boxes():
    """detector(rgb) -> boxes of safedrive_detect's default model, on the CPU."""
    from safedrive_detect.detector import Detector, DetectorConfig
    detector = Detector(DetectorConfig(use_cuda=False))
    return lambda rgb: [(d.x1, d.y1, d.x2, d.y2) for d in detector.detect(rgb)]


def main(argv=None):
    parser = argparse.ArgumentParser(prog='safedrive-eval-egomotion',
                                     description=__doc__.splitlines()[0])
    parser.add_argument('--kitti', default='../shared/kitti', help='the shared KITTI folder')
    parser.add_argument('--bag', default='bags/kitti_2011_09_26_drive_0052',
                        help='bag with camera images and a reference /vehicle/twist')
    parser.add_argument('--params', default=str(PARAMS_FILE),
                        help='egomotion parameters YAML (default: the package config)')
    parser.add_argument('--no-detector', action='store_true',
                        help='do not mask detections (the node without /detections)')
    parser.add_argument('--stopped-below', type=float, default=0.2, metavar='MPS',
                        help='the reference counts as stopped below this speed (default 0.2)')
    parser.add_argument('--out', default='out', help='folder for the table and the plot')
    args = parser.parse_args(argv)
    import cv2
    cv2.setNumThreads(1)   # CPU per frame as in the graph: one thread per node
    try:
        values = {k: v for k, v in load_params_file(args.params).items()
                  if k not in ('frame_id', 'use_detections', 'detections_max_age_s')}
        config, _ = from_values(values)
        detector = None if args.no_detector else detector_boxes()
        runs = [('KITTI raw 2011_09_26_drive_0002 (PNG) vs oxts vf',
                 evaluation.kitti_raw_frames(Path(args.kitti) / DRIVE_0002)),
                (f'{Path(args.bag).name} (JPEG bag) vs lidar odometry',
                 evaluation.bag_frames(args.bag))]
        evaluations = [evaluation.evaluate(name, frames, config, detector)
                       for name, frames in runs]
    except (ValueError, FileNotFoundError) as error:
        print(f'safedrive-eval-egomotion: {error}', file=sys.stderr)
        return 2
    summaries = [evaluation.summarise(e, args.stopped_below) for e in evaluations]
    table = evaluation.format_table(summaries)
    detail = [f'Detections masked: {"no" if args.no_detector else "yes (safedrive_detect)"}; '
              f'reference stopped below {args.stopped_below} m/s; errors over valid pairs; '
              'CPU = time.process_time of EgoMotionEstimator.update per frame '
              '(detector excluded).']
    for e in evaluations:
        invalid = [r for r in e.results[1:] if not r.estimate.valid]
        kinds = {}
        for r in invalid:   # one line per kind of reason, numbers left out
            kind = re.sub(r'-?\d+(\.\d+)?', '#', r.estimate.reason.split(';')[0])
            kinds[kind] = kinds.get(kind, 0) + 1
        detail.append(f'{e.name}: {len(invalid)} invalid pair(s)' + ''.join(
            f'; {count}x "{kind}"' for kind, count in sorted(kinds.items())))
    report = table + '\n\n' + '\n'.join(f'- {line}' for line in detail) + '\n'
    print(report)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / 'egomotion_eval.md').write_text(report)
    evaluation.plot(evaluations, out / 'egomotion_speed.png')
    print(f'wrote {out / "egomotion_eval.md"} and {out / "egomotion_speed.png"}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
