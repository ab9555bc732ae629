# SPDX-License-Identifier: Apache-2.0
"""Per-class recall and precision of the detector against KITTI object labels (label_2).

Rules (close to the KITTI devkit's "moderate" setting, on 2D boxes):
- a labelled object counts when it is at least MIN_HEIGHT_PX tall and not heavily occluded
  (occluded 0 or 1); a detection matches it with IoU >= MIN_IOU and the same class;
- detections on objects that do not count (too small, occluded, DontCare regions, and the
  devkit's neighbouring classes: Van for Car, Person_sitting for Pedestrian) are neither
  true nor false positives.

`python -m safedrive_detect.evaluation [OBJECT_TRAINING_DIR]` prints the table.
"""
import argparse
from dataclasses import dataclass
from pathlib import Path
import sys

import numpy as np

from safedrive_common.kitti import KITTI_CLASSES, read_object_labels
from safedrive_detect.yolo import iou_matrix

MIN_IOU = 0.5
MIN_HEIGHT_PX = 25.0
MAX_OCCLUSION = 1
NEIGHBOURS = {'Car': ('Van',), 'Van': ('Car',), 'Pedestrian': ('Person_sitting',)}


@dataclass
class ClassCounts:
    true_positives: int = 0
    false_positives: int = 0
    false_negatives: int = 0

    @property
    def recall(self):
        found = self.true_positives + self.false_negatives
        return self.true_positives / found if found else float('nan')

    @property
    def precision(self):
        claimed = self.true_positives + self.false_positives
        return self.true_positives / claimed if claimed else float('nan')


def _counts(label):
    return label.box_height_px >= MIN_HEIGHT_PX and 0 <= label.occluded <= MAX_OCCLUSION


def _inside_fraction(detection_box, region):
    """Fraction of the detection's area inside a DontCare region."""
    width = min(detection_box[2], region[2]) - max(detection_box[0], region[0])
    height = min(detection_box[3], region[3]) - max(detection_box[1], region[1])
    area = (detection_box[2] - detection_box[0]) * (detection_box[3] - detection_box[1])
    return max(width, 0) * max(height, 0) / max(area, 1e-9)


def match_frame(detections, labels, totals):
    """Add one frame's TP/FP/FN per KITTI class to `totals` ({class: ClassCounts})."""
    dont_care = [lab.box for lab in labels if lab.type == 'DontCare']
    for kitti_class in KITTI_CLASSES:
        counts = totals.setdefault(kitti_class, ClassCounts())
        wanted = [lab.box for lab in labels if lab.type == kitti_class and _counts(lab)]
        ignored = [lab.box for lab in labels if
                   (lab.type == kitti_class and not _counts(lab))
                   or lab.type in NEIGHBOURS.get(kitti_class, ())]
        mine = sorted((d for d in detections if d.class_name == kitti_class),
                      key=lambda d: -d.score)
        matched = set()
        for det in mine:
            box = (det.x1, det.y1, det.x2, det.y2)
            if wanted:
                ious = iou_matrix(box, wanted)[0]
                ious[list(matched)] = -1.0
                best = int(np.argmax(ious))
                if ious[best] >= MIN_IOU:
                    matched.add(best)
                    counts.true_positives += 1
                    continue
            on_ignored = bool(ignored) and iou_matrix(box, ignored).max() >= MIN_IOU
            in_dont_care = any(_inside_fraction(box, r) >= 0.5 for r in dont_care)
            if not (on_ignored or in_dont_care):
                counts.false_positives += 1
        counts.false_negatives += len(wanted) - len(matched)
    return totals


def evaluate(detector, training_dir):
    """Run `detector` over image_2/*.png of a KITTI object training folder."""
    import cv2

    training_dir = Path(training_dir)
    images = sorted((training_dir / 'image_2').glob('*.png'))
    if not images:
        raise FileNotFoundError(f'{training_dir / "image_2"}: no .png images')
    totals = {}
    for image_path in images:
        bgr = cv2.imread(str(image_path), cv2.IMREAD_COLOR)
        if bgr is None:
            raise ValueError(f'{image_path}: not a readable image')
        labels = read_object_labels(training_dir / 'label_2' / f'{image_path.stem}.txt')
        match_frame(detector.detect(bgr[..., ::-1]), labels, totals)
    return totals, len(images)


def format_table(totals, frames, title=''):
    lines = [title] if title else []
    lines.append(f'{"class":<11}{"labels":>7}{"TP":>5}{"FP":>5}{"FN":>5}'
                 f'{"recall":>8}{"precision":>11}   ({frames} frames, IoU >= {MIN_IOU}, '
                 f'>= {MIN_HEIGHT_PX:.0f} px, occluded <= {MAX_OCCLUSION})')
    for name, c in totals.items():
        lines.append(f'{name:<11}{c.true_positives + c.false_negatives:>7}'
                     f'{c.true_positives:>5}{c.false_positives:>5}{c.false_negatives:>5}'
                     f'{c.recall:>8.2f}{c.precision:>11.2f}')
    return '\n'.join(lines)


def main(argv=None):
    from safedrive_detect.detector import Detector, DetectorConfig

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('training_dir', nargs='?',
                        default=str(Path(__file__).resolve().parents[4] / 'shared' / 'kitti' /
                                    'object' / 'training'))
    parser.add_argument('--input-width', type=int, default=640)
    parser.add_argument('--input-height', type=int, default=192)
    parser.add_argument('--score-threshold', type=float, default=0.25)
    args = parser.parse_args(argv)
    config = DetectorConfig(input_width=args.input_width, input_height=args.input_height,
                            score_threshold=args.score_threshold)
    totals, frames = evaluate(Detector(config), args.training_dir)
    print(format_table(totals, frames, f'input {args.input_width}x{args.input_height}, '
                                       f'score >= {args.score_threshold}'))
    return 0


if __name__ == '__main__':
    sys.exit(main())
