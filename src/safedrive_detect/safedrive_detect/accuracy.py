# SPDX-License-Identifier: Apache-2.0
"""Which detector configuration ranging can trust: vehicle recall, box-bottom error, far cars.

safedrive-detect-accuracy [--configs 640x192,832x256,1248x384,640x192+band128] [--int8]

Per configuration, on the KITTI object frames (label_2):
- vehicle recall at IoU >= 0.5 for the devkit's easy / moderate / hard sets (min height
  40/25/25 px, occlusion <= 0/1/2, truncation <= 0.15/0.30/0.50); a vehicle is a Car, Van,
  Truck or Tram label, found by a detection of any vehicle class (COCO has no van);
- box-bottom error: detection y2 - label y2 [px] of the matched vehicles (what ranging
  turns into distance), median |error|, RMS and mean, overall and per label distance band;
- recall per distance band over every labelled vehicle (any size, occlusion <= 2), which
  shows the far ones (beyond 50 m they are all below the 25 px of "moderate");
- on the raw drives (no labels) the vehicles found beyond 50 m by their lidar range;
- median detect() time on this machine (interleaved, so the configurations share the load).

Also the agreement of two detectors (INT8 against fp32): recall of the reference's boxes
by the candidate's (same class, IoU >= 0.5) and their mean IoU.
"""
import argparse
from dataclasses import dataclass, field, replace
from pathlib import Path
import sys
import time

import numpy as np

from safedrive_common.kitti import (read_calib_file, read_object_labels,
                                    read_raw_camera_calibration)
from safedrive_common.machine import cpu_description
from safedrive_detect.yolo import iou_matrix

MIN_IOU = 0.5
VEHICLE_LABELS = ('Car', 'Van', 'Truck', 'Tram')
VEHICLE_CLASSES = ('Car', 'Van', 'Truck', 'Tram')   # detector classes that are vehicles
# KITTI devkit difficulty sets: (min box height px, max occlusion, max truncation).
DIFFICULTIES = {'easy': (40.0, 0, 0.15), 'moderate': (25.0, 1, 0.30), 'hard': (25.0, 2, 0.50)}
DISTANCE_BANDS_M = ((0.0, 20.0), (20.0, 30.0), (30.0, 50.0), (50.0, float('inf')))
# Reference boxes on the unlabelled drives: the finest full-frame configuration, in fp32.
REFERENCE = '1248x384:fp32'
HEIGHT_BANDS_PX = ((60.0, 1e4), (30.0, 60.0), (0.0, 30.0))
KITTI_DIR = Path(__file__).resolve().parents[4] / 'shared' / 'kitti'
RAW_DAY = Path('raw') / '2011_09_26'
LIDAR_DRIVES = ('2011_09_26_drive_0002_sync', '2011_09_26_drive_0052_sync')


def in_difficulty(label, difficulty):
    min_height, max_occlusion, max_truncation = DIFFICULTIES[difficulty]
    return (label.box_height_px >= min_height and 0 <= label.occluded <= max_occlusion
            and label.truncated <= max_truncation)


def distance_band(distance_m):
    for low, high in DISTANCE_BANDS_M:
        if low <= distance_m < high:
            return f'{low:.0f}-{high:.0f} m' if high != float('inf') else f'>{low:.0f} m'
    return 'behind'


def _greedy_pairs(ious, min_iou=MIN_IOU):
    """One-to-one (row, column) pairs, highest IoU first, each >= min_iou."""
    pairs, ious = [], np.array(ious, dtype=float, copy=True)
    while ious.size and ious.max() >= min_iou:
        row, column = np.unravel_index(int(np.argmax(ious)), ious.shape)
        pairs.append((int(row), int(column), float(ious[row, column])))
        ious[row, :] = -1.0
        ious[:, column] = -1.0
    return pairs


def _box(detection):
    return (detection.x1, detection.y1, detection.x2, detection.y2)


def match_vehicles(detections, labels):
    """[(label, detection or None)] for every vehicle label; greedy IoU >= 0.5 matching."""
    wanted = [lab for lab in labels if lab.type in VEHICLE_LABELS]
    found = [d for d in detections if d.class_name in VEHICLE_CLASSES]
    matched = {}
    if wanted and found:
        ious = iou_matrix([lab.box for lab in wanted], [_box(d) for d in found])
        matched = {row: found[column] for row, column, _ in _greedy_pairs(ious)}
    return [(lab, matched.get(i)) for i, lab in enumerate(wanted)]


@dataclass
class VehicleStats:
    pairs: list = field(default_factory=list)      # (label, detection or None)
    false_positives: int = 0
    frames: int = 0

    def add_frame(self, detections, labels):
        pairs = match_vehicles(detections, labels)
        self.pairs += pairs
        self.frames += 1
        used = {id(d) for _, d in pairs if d is not None}
        others = [lab.box for lab in labels if lab.type not in VEHICLE_LABELS]
        for d in detections:
            if d.class_name not in VEHICLE_CLASSES or id(d) in used:
                continue
            # On another labelled object or a DontCare region: neither true nor false.
            if others and iou_matrix(_box(d), others).max() >= 0.3:
                continue
            on_vehicle = [lab.box for lab, _ in pairs]
            if on_vehicle and iou_matrix(_box(d), on_vehicle).max() >= MIN_IOU:
                continue   # a duplicate on a found vehicle is counted by NMS tests, not here
            self.false_positives += 1

    def recall(self, keep):
        chosen = [d is not None for lab, d in self.pairs if keep(lab)]
        return (sum(chosen), len(chosen))

    def bottom_errors_px(self, keep=lambda label: True):
        return np.array([d.y2 - lab.box[3] for lab, d in self.pairs
                         if d is not None and keep(lab)])


def agreement(reference_frames, candidate_frames):
    """(found, total, mean IoU): reference boxes matched by a candidate box of their class."""
    found = total = 0
    ious_found = []
    for reference, candidate in zip(reference_frames, candidate_frames):
        total += len(reference)
        for name in {d.class_name for d in reference}:
            ref = [_box(d) for d in reference if d.class_name == name]
            cand = [_box(d) for d in candidate if d.class_name == name]
            if cand:
                pairs = _greedy_pairs(iou_matrix(ref, cand))
                found += len(pairs)
                ious_found += [iou for _, _, iou in pairs]
    return found, total, float(np.mean(ious_found)) if ious_found else float('nan')


def object_frames(training_dir):
    """[(name, rgb, labels)] of a KITTI object training folder."""
    import cv2
    training_dir = Path(training_dir)
    images = sorted((training_dir / 'image_2').glob('*.png'))
    if not images:
        raise FileNotFoundError(f'{training_dir / "image_2"}: no .png images')
    frames = []
    for path in images:
        bgr = cv2.imread(str(path), cv2.IMREAD_COLOR)
        if bgr is None:
            raise ValueError(f'{path}: not a readable image')
        labels = read_object_labels(training_dir / 'label_2' / f'{path.stem}.txt')
        frames.append((path.stem, np.ascontiguousarray(bgr[..., ::-1]), labels))
    return frames


def raw_frames(kitti_dir, drive, step=1):
    """[(name, rgb, lidar points Nx3 in the velodyne frame)] of one raw drive."""
    import cv2
    folder = Path(kitti_dir) / RAW_DAY / drive
    frames = []
    for path in sorted((folder / 'image_02' / 'data').glob('*.png'))[::step]:
        bgr = cv2.imread(str(path), cv2.IMREAD_COLOR)
        scan = folder / 'velodyne_points' / 'data' / f'{path.stem}.bin'
        points = np.fromfile(scan, np.float32).reshape(-1, 4)[:, :3] if scan.is_file() \
            else np.zeros((0, 3), np.float32)
        frames.append((f'{drive[17:21]}/{path.stem[-3:]}',
                       np.ascontiguousarray(bgr[..., ::-1]), points))
    return frames


def lidar_projector(kitti_dir):
    """Function velodyne points -> (u, v, depth_m) in image 2 of day 2011_09_26."""
    day = Path(kitti_dir) / RAW_DAY
    camera = read_raw_camera_calibration(day / 'calib_cam_to_cam.txt')
    velo = read_calib_file(day / 'calib_velo_to_cam.txt')
    rigid = np.eye(4)
    rigid[:3, :3] = velo['R'].reshape(3, 3)
    rigid[:3, 3] = velo['T']
    rect = np.eye(4)
    rect[:3, :3] = camera.R_rect
    projection = camera.P_rect @ rect @ rigid

    def project(points):
        points = points[points[:, 0] > 1.0]       # in front of the car
        uvw = np.c_[points, np.ones(len(points))] @ projection.T
        return uvw[:, 0] / uvw[:, 2], uvw[:, 1] / uvw[:, 2], uvw[:, 2]
    return project


def lidar_range_m(box, projected):
    """Range of the nearest surface in the box's centre (lidar), NaN with < 3 points."""
    u, v, depth = projected
    x1, y1, x2, y2 = box
    width, height = x2 - x1, y2 - y1
    inside = ((u > x1 + 0.25 * width) & (u < x2 - 0.25 * width)
              & (v > y1 + 0.2 * height) & (v < y2 - 0.2 * height))
    if inside.sum() < 3:
        return float('nan')
    return float(np.percentile(depth[inside], 20))   # the object, not the road behind it


def parse_config(spec, base):
    """'832x256', '640x192+band128', '640x192+band128x640@0.5', ':int8'/':fp32' -> config.

    band ROWSxCOLUMNS@CENTRE: band_height_px, band_width_px, band_centre_fraction.
    """
    text, _, precision = spec.partition(':')
    size, _, band = text.partition('+band')
    width, height = (int(v) for v in size.lower().split('x'))
    band, _, centre = band.partition('@')
    band_height, _, band_width = band.partition('x')
    return replace(base, input_width=width, input_height=height,
                   band_height_px=int(band_height or 0), band_width_px=int(band_width or 0),
                   band_centre_fraction=float(centre or base.band_centre_fraction),
                   precision=precision or base.precision)


def time_ms(detector, rgb):
    start = time.perf_counter()
    detections = detector.detect(rgb)
    return detections, 1e3 * (time.perf_counter() - start)


def evaluate_configs(detectors, kitti_dir, lidar_step=3, reference=None):
    """Run every detector over the object frames and the lidar drives, interleaved."""
    stats = {name: VehicleStats() for name in detectors}
    times = {name: [] for name in detectors}
    far = {name: [] for name in detectors}
    ranged = {name: [] for name in detectors}   # (reference height, bottom difference)
    warm = object_frames(Path(kitti_dir) / 'object' / 'training')[0][1]
    for detector in detectors.values():   # first runs allocate; keep them out of the times
        for _ in range(3):
            detector.detect(warm)
    for _, rgb, labels in object_frames(Path(kitti_dir) / 'object' / 'training'):
        for name, detector in detectors.items():
            detections, ms = time_ms(detector, rgb)
            stats[name].add_frame(detections, labels)
            times[name].append(ms)
    project = lidar_projector(kitti_dir)
    for drive in LIDAR_DRIVES:
        for frame_name, rgb, points in raw_frames(kitti_dir, drive, lidar_step):
            projected = project(points)
            reference_boxes = [d for d in reference.detect(rgb) if d.class_name in
                               VEHICLE_CLASSES] if reference is not None else []
            for name, detector in detectors.items():
                detections, ms = time_ms(detector, rgb)
                times[name].append(ms)
                vehicles = [d for d in detections if d.class_name in VEHICLE_CLASSES]
                for d in vehicles:
                    range_m = lidar_range_m(_box(d), projected)
                    if range_m > 50.0:
                        far[name].append((frame_name, d, range_m))
                if reference_boxes:
                    ranged[name] += bottom_against(vehicles, reference_boxes)
    return stats, times, far, ranged


def bottom_against(detections, reference):
    """[(reference box height, y2 - reference y2)] of IoU >= 0.5 pairs."""
    if not detections:
        return []
    pairs = _greedy_pairs(iou_matrix([_box(d) for d in reference],
                                     [_box(d) for d in detections]))
    return [(reference[r].y2 - reference[r].y1, detections[c].y2 - reference[r].y2)
            for r, c, _ in pairs]


def format_tables(stats, times, far, ranged):
    lines = ['vehicle recall at IoU >= 0.5 (found/labelled), KITTI object frames',
             f'{"config":<22}{"ms":>6}' + ''.join(f'{d:>11}' for d in DIFFICULTIES)
             + ''.join(f'{distance_band(lo):>11}' for lo, _ in DISTANCE_BANDS_M)
             + f'{"FP":>5}']
    for name, s in stats.items():
        cells = [s.recall(lambda lab, d=d: in_difficulty(lab, d)) for d in DIFFICULTIES]
        cells += [s.recall(lambda lab, lo=lo: distance_band(lab.location[2]) ==
                           distance_band(lo) and lab.occluded <= 2)
                  for lo, _ in DISTANCE_BANDS_M]
        lines.append(f'{name:<22}{np.median(times[name]):>6.1f}'
                     + ''.join(f'{f"{a}/{b}":>11}' for a, b in cells) + f'{s.false_positives:>5}')
    lines += ['', 'box-bottom error, detection y2 - label y2 [px], matched vehicles',
              f'{"config":<22}{"n":>4}{"median|e|":>11}{"RMS":>7}{"mean":>7}'
              + ''.join(f'{distance_band(lo) + " RMS":>14}' for lo, _ in DISTANCE_BANDS_M)]
    for name, s in stats.items():
        errors = s.bottom_errors_px()
        rms = float(np.sqrt(np.mean(errors ** 2))) if errors.size else float('nan')
        row = (f'{name:<22}{errors.size:>4}{np.median(np.abs(errors)):>11.1f}{rms:>7.1f}'
               f'{errors.mean():>7.1f}') if errors.size else f'{name:<22}{0:>4}'
        for lo, _ in DISTANCE_BANDS_M:
            band = s.bottom_errors_px(lambda lab, lo=lo: distance_band(lab.location[2]) ==
                                      distance_band(lo))
            cell = f'{np.sqrt(np.mean(band ** 2)):.1f} ({band.size})' if band.size else '-'
            row += f'{cell:>14}'
        lines.append(row)
    lines += ['', f'box bottom against the {REFERENCE} boxes on raw drives 0002 + 0052 '
              '(no labels there): median and p90 of |y2 - reference y2| [px] (n), by '
              'reference box height']
    lines.append(f'{"config":<22}' + ''.join(
        f'{f"{lo:.0f}-{hi:.0f} px" if hi < 1e3 else f">{lo:.0f} px":>20}'
        for lo, hi in HEIGHT_BANDS_PX))
    for name, pairs in ranged.items():
        row = f'{name:<22}'
        for lo, hi in HEIGHT_BANDS_PX:
            error = np.abs([e for h, e in pairs if lo <= h < hi])
            cell = f'{np.median(error):.1f} {np.percentile(error, 90):.1f} ({error.size})' \
                if error.size else '-'
            row += f'{cell:>20}'
        lines.append(row)
    lines += ['', 'vehicles found beyond 50 m (lidar range of the box) on raw drives '
              '0002 and 0052 (no labels there)']
    for name, hits in far.items():
        shown = ', '.join(f'{frame} {d.class_name} {r:.0f} m ({d.y2 - d.y1:.0f} px)'
                          for frame, d, r in hits[:6])
        lines.append(f'{name:<22}{len(hits):>3}  {shown}')
    return '\n'.join(lines)


def format_agreement(specs, base, kitti_dir):
    """INT8 against fp32 (same class, IoU >= 0.5) per configuration on drive 0052."""
    from safedrive_detect.detector import Detector
    frames = [rgb for _, rgb, _ in raw_frames(kitti_dir, LIDAR_DRIVES[1], 2)]
    lines = [f'{"config":<22}{"fp32 boxes found by INT8":>26}{"mean IoU":>10}'
             f'{"of fp32 >= 0.35":>17}   (drive 0052, {len(frames)} frames)']
    for spec in specs:
        spec = spec.partition(':')[0]
        boxes = {}
        for precision in ('fp32', 'int8'):
            detector = Detector(parse_config(f'{spec}:{precision}', base))
            boxes[precision] = [detector.detect(rgb) for rgb in frames]
        found, total, mean_iou = agreement(boxes['fp32'], boxes['int8'])
        sure = [[d for d in frame if d.score >= 0.35] for frame in boxes['fp32']]
        sure_found, sure_total, _ = agreement(sure, boxes['int8'])
        lines.append(f'{spec:<22}{f"{found}/{total} = {found / total:.3f}":>26}'
                     f'{mean_iou:>10.3f}{f"{sure_found}/{sure_total}":>17}')
    return '\n'.join(lines)


def main(argv=None):
    from safedrive_detect.detector import Detector, DetectorConfig
    parser = argparse.ArgumentParser(prog='safedrive-detect-accuracy',
                                     description=__doc__.splitlines()[0])
    parser.add_argument('--kitti', default=str(KITTI_DIR))
    parser.add_argument('--configs', default='640x192,832x256,1248x384,640x192+band128',
                        help='comma-separated WxH[+bandROWS[xCOLUMNS][@CENTRE]][:int8|:fp32]')
    parser.add_argument('--precision', default='int8', choices=('int8', 'fp32'))
    parser.add_argument('--threads', type=int, default=1)
    parser.add_argument('--lidar-step', type=int, default=3,
                        help='every Nth frame of the raw drives')
    parser.add_argument('--agreement', action='store_true',
                        help='instead: INT8 against fp32 per configuration on drive 0052 '
                             '(every 2nd frame; the INT8 calibration never sees it)')
    args = parser.parse_args(argv)
    base = DetectorConfig(precision=args.precision, threads=args.threads, use_cuda=False)
    if args.agreement:
        print(format_agreement(args.configs.split(','), base, args.kitti))
        return 0
    detectors = {spec: Detector(parse_config(spec, base)) for spec in args.configs.split(',')}
    print(f'precision {args.precision} unless named, {args.threads} onnxruntime thread(s); '
          f'{cpu_description()} at start')
    reference = Detector(parse_config(REFERENCE, base))
    print(format_tables(*evaluate_configs(detectors, args.kitti, args.lidar_step, reference)))
    return 0


if __name__ == '__main__':
    sys.exit(main())
