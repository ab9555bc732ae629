# SPDX-License-Identifier: Apache-2.0
"""safedrive-eval-ranging: ranging error against ground truth, per distance band and class.

Sources of frames and truth:
- `--kitti-tracking FOLDER` (label_02/ + calib/, e.g. ../shared/kitti/tracking/training):
  the label boxes of every frame ranged by the core, every labelled object counted; per
  band 0-10 ... 40-50 m: RMSE, bias, share > 2 m off, lateral, sigma coverage, per class
  family and status (tracking_eval.py); `--csv FILE` one row per object;
- `--raw-drive DRIVE` (KITTI raw synced drive with velodyne_points): detector boxes against
  the lidar truth (lidar_truth.py), the lead car frame by frame;
- a KITTI object folder (image_2/, label_2/, calib/): truth from the label's 3D box;
- a bag (MCAP) with camera/image_raw, camera/camera_info and safedrive_msgs
  GroundTruthObjectArray on /ground_truth/objects (e.g. from kitti2bag with tracklets).
Boxes to range:
- `--boxes labels`: the truth's own image boxes ('oracle detections'): measures ranging
  alone, without detection error;
- `--boxes detector`: safedrive_detect's detector on the image (the real pipeline).
Matched (IoU >= 0.5, same class family), untruncated objects nearer than --max-distance-m
with status OK go into the table; the paper's limits are printed beside it.
"""
import argparse
from pathlib import Path
import sys

import numpy as np

from safedrive_ranging import evaluation
from safedrive_ranging.camera_model import CameraModel
from safedrive_ranging.ranging import range_boxes, STATUS_NAMES, STATUS_OK
from safedrive_ranging.settings import (DEFAULTS, from_values, load_params_file,
                                        PARAMS_FILE)


def kitti_object_frames(folder):
    """(name, rgb, P, labels) per frame of a KITTI object training folder."""
    import cv2
    from safedrive_common.kitti import read_object_calibration, read_object_labels

    folder = Path(folder)
    images = sorted((folder / 'image_2').glob('*.png'))
    if not images:
        raise FileNotFoundError(f'{folder}/image_2: no .png frames')
    for image_path in images:
        bgr = cv2.imread(str(image_path))
        if bgr is None:
            raise FileNotFoundError(f'{image_path}: cannot read the image')
        calib = read_object_calibration(folder / 'calib' / f'{image_path.stem}.txt')
        labels = read_object_labels(folder / 'label_2' / f'{image_path.stem}.txt')
        yield image_path.stem, bgr[..., ::-1], calib.P2, labels


def kitti_truths(labels, camera):
    """TruthObjects of the labels, plus the DontCare boxes (detections there are ignored)."""
    truths = [evaluation.kitti_label_truth(label, camera)
              for label in labels if label.type != 'DontCare']
    dont_care = [label.box for label in labels if label.type == 'DontCare']
    return truths, dont_care


def bag_frames(path, image_topic, info_topic, truth_topic):
    """(name, rgb, P, truth message) per image that has ground truth of the same stamp.

    Images are read from `image_topic` (sensor_msgs/Image) or, when the bag has only
    that, from `image_topic`/compressed (sensor_msgs/CompressedImage, as kitti2bag writes).
    """
    import cv2
    from rosbags.highlevel import AnyReader
    from safedrive_common.bag_types import typestore
    from safedrive_common.image import image_to_rgb

    def stamp_of(msg):
        return int(msg.header.stamp.sec) * 10 ** 9 + int(msg.header.stamp.nanosec)

    with AnyReader([Path(path)], default_typestore=typestore()) as reader:
        by_topic = {c.topic: c for c in reader.connections}
        if image_topic not in by_topic and f'{image_topic}/compressed' in by_topic:
            image_topic = f'{image_topic}/compressed'
        for topic in (image_topic, info_topic, truth_topic):
            if topic not in by_topic:
                raise ValueError(f'{path}: no topic {topic}')
        # Small messages first, then the images one at a time.
        infos, truths = {}, {}
        for connection, _, raw in reader.messages(
                connections=[by_topic[info_topic], by_topic[truth_topic]]):
            msg = reader.deserialize(raw, connection.msgtype)
            (infos if connection.topic == info_topic else truths)[stamp_of(msg)] = msg
        if not infos:
            raise ValueError(f'{path}: {info_topic} has no messages')
        any_info = next(iter(infos.values()))
        for connection, _, raw in reader.messages(connections=[by_topic[image_topic]]):
            msg = reader.deserialize(raw, connection.msgtype)
            stamp = stamp_of(msg)
            if stamp not in truths:
                continue
            if connection.msgtype.endswith('CompressedImage'):
                rgb = cv2.imdecode(np.asarray(msg.data, np.uint8), cv2.IMREAD_COLOR)[..., ::-1]
            else:
                rgb = image_to_rgb(msg)
            P = np.asarray(infos.get(stamp, any_info).p, float).reshape(3, 4)
            yield str(stamp), np.ascontiguousarray(rgb), P, truths[stamp]


def bag_truths(message, camera):
    truths = []
    for obj in message.objects:
        center = (obj.center.x, obj.center.y, obj.center.z)
        box = evaluation.projected_box(camera, center, obj.length_m, obj.width_m,
                                       obj.height_m, obj.yaw_rad)
        if box is None:
            continue
        truths.append(evaluation.TruthObject(
            obj.class_name, obj.nearest_face.x, obj.nearest_face.y, box,
            truncated=float(obj.truncation), occluded=int(obj.occlusion)))
    return truths


class DetectorBoxes:
    """Boxes from safedrive_detect's detector (loaded on first use)."""

    def __init__(self, input_size=None):
        from safedrive_detect.detector import Detector, DetectorConfig
        config = DetectorConfig()
        if input_size:
            config.input_width, config.input_height = input_size
        self.detector = Detector(config)
        self.input_size = (config.input_width, config.input_height)

    def __call__(self, rgb, truths):
        detections = self.detector.detect(rgb)
        return ([(d.x1, d.y1, d.x2, d.y2) for d in detections],
                [d.class_name for d in detections])


def label_boxes(rgb, truths):
    return [t.box for t in truths], [t.class_name for t in truths]


def evaluate_frame(name, camera, boxes, classes, truths, dont_care, config, counts):
    """ErrorRecords of one frame's matched objects; bumps counts."""
    result = range_boxes(camera, np.asarray(boxes, float).reshape(-1, 4), classes, config)
    matches = evaluation.match(boxes, classes, [t.box for t in truths],
                               [t.class_name for t in truths])
    counts['truth'] += len(truths)
    counts['detections'] += len(boxes)
    counts['matched'] += len(matches)
    matched_detections = {d for d, _, _ in matches}
    for d in set(range(len(boxes))) - matched_detections:
        ignored = len(dont_care) and evaluation.iou(np.asarray(boxes[d], float),
                                                    dont_care).max() >= 0.5
        counts['dont_care' if ignored else 'false_positives'] += 1
    records = []
    for d, t, _ in matches:
        truth, status = truths[t], int(result.status[d])
        counts[f'status {STATUS_NAMES[status]}'] = \
            counts.get(f'status {STATUS_NAMES[status]}', 0) + 1
        records.append(evaluation.ErrorRecord(
            name, truth.class_name, truth.longitudinal_m, truth.lateral_m,
            float(result.longitudinal_m[d] - truth.longitudinal_m),
            float(result.lateral_m[d] - truth.lateral_m), status, truth.truncated))
    return records


def run_tracking(args, values):
    from safedrive_common.kitti import tracking_sequences
    from safedrive_ranging import tracking_eval
    from safedrive_ranging.pitch import HorizonEstimator

    mount, config = from_values(values)
    estimate_pitch = bool(values.get('estimate_pitch', DEFAULTS['estimate_pitch']))
    if args.no_pitch:
        estimate_pitch = False
    tau = float(values.get('pitch_correlation_s', DEFAULTS['pitch_correlation_s']))
    sequences = tracking_sequences(args.kitti_tracking, args.sequences)
    parts = []
    for sequence in sequences:
        estimator = HorizonEstimator(config, tau, enabled=estimate_pitch)

        def ranger(camera, boxes, classes, estimator=estimator):
            return estimator.range_frame(camera, boxes, classes)[0]
        parts.append(tracking_eval.range_sequence(sequence, mount, config,
                                                  args.image_size, ranger))
    columns = tracking_eval.concatenate(parts)
    title = (f'safedrive-eval-ranging: label boxes of {Path(args.kitti_tracking).name} '
             f'sequences {" ".join(s.name for s in sequences)}, method={config.method}, '
             f'pitch={"estimated" if estimate_pitch else "calibrated"}')
    text = tracking_eval.format_tables(columns, title)
    print(text, flush=True)
    if args.csv:
        tracking_eval.write_csv(columns, args.csv)
        print(f'wrote {args.csv} ({len(columns["frame"])} rows)')
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        (out / 'ranging_tracking.txt').write_text(text + '\n')
        tracking_eval.plot(columns, out / 'ranging_tracking.png', title)
        print(f'wrote {out}/ranging_tracking.txt and .png')
    return 0


def run_raw_drive(args, values):
    from safedrive_eval.ranging import raw_drive_eval

    mount, config = from_values(values)
    estimate_pitch = bool(values.get('estimate_pitch', DEFAULTS['estimate_pitch'])) \
        and not args.no_pitch
    tau = float(values.get('pitch_correlation_s', DEFAULTS['pitch_correlation_s']))
    text, rows = raw_drive_eval.evaluate_drive(args.raw_drive, mount, config, estimate_pitch,
                                               tau, args.cache)
    print(text, flush=True)
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        stem = out / f'ranging_{Path(args.raw_drive).name}'
        stem.with_suffix('.txt').write_text(text + '\n')
        print(f'wrote {stem}.txt')
        if any(r[1] for r in rows):
            raw_drive_eval.plot_lead(rows, stem.with_suffix('.png'),
                                     f'{Path(args.raw_drive).name}: detector boxes vs lidar')
            print(f'wrote {stem}.png')
    return 0


def run(args):
    values = load_params_file(args.params)
    if args.method:
        values = {**values, 'method': args.method}
    # Label boxes are the projections of 3D boxes (tracking labels: within 1 px): their
    # bottom is the near face's road line. Detector boxes: as the params file says.
    labels = args.kitti_tracking or (args.boxes == 'labels' and not args.raw_drive)
    if args.box_bottom or labels:
        values = {**values, 'box_bottom': args.box_bottom or 'near_face'}
    if args.kitti_tracking:
        return run_tracking(args, values)
    if args.raw_drive:
        return run_raw_drive(args, values)
    if args.method:
        values = {**values, 'method': args.method}
    mount, config = from_values(values)
    boxes_of = DetectorBoxes(args.detector_input) if args.boxes == 'detector' \
        else label_boxes
    counts = {'truth': 0, 'detections': 0, 'matched': 0, 'false_positives': 0,
              'dont_care': 0}
    records = []
    if args.kitti:
        for name, rgb, P, labels in kitti_object_frames(args.kitti):
            camera = CameraModel(P, mount, (rgb.shape[1], rgb.shape[0]))
            truths, dont_care = kitti_truths(labels, camera)
            boxes, classes = boxes_of(rgb, truths)
            records += evaluate_frame(name, camera, boxes, classes, truths, dont_care,
                                      config, counts)
        source = args.kitti
    else:
        for name, rgb, P, truth_msg in bag_frames(args.bag, args.image_topic,
                                                  args.camera_info_topic,
                                                  args.ground_truth_topic):
            camera = CameraModel(P, mount, (rgb.shape[1], rgb.shape[0]))
            truths = bag_truths(truth_msg, camera)
            boxes, classes = boxes_of(rgb, truths)
            records += evaluate_frame(name, camera, boxes, classes, truths, [], config,
                                      counts)
        source = args.bag
    kept = [r for r in records if r.status == STATUS_OK
            and r.truncated <= args.max_truncation
            and r.truth_longitudinal_m < args.max_distance_m]
    boxes = 'labels' if args.boxes == 'labels' else \
        'detector {}x{}'.format(*boxes_of.input_size)
    title = f'ranging error, method={config.method}, boxes={boxes}, {Path(source).name}'
    table = evaluation.format_table(evaluation.summarise(
        kept, bands=tuple(b for b in evaluation.BANDS_M if b[0] < args.max_distance_m)))
    near_lane = evaluation.near_lane_lateral(kept)
    lines = [title, f'counts: {counts}',
             f'in table: {len(kept)} matched, status ok, truncation <= {args.max_truncation}, '
             f'truth < {args.max_distance_m:g} m', table,
             'paper: lateral RMSE < {:.1f} m overall; here: {:.2f} m overall, '
             '{:.2f} m (n={}) for |lateral| < 5 m'.format(
                 evaluation.PAPER_LATERAL_RMSE_M, evaluation.error_stats(kept)[3],
                 near_lane[1], near_lane[0])]
    if args.per_object:
        lines.append('per object: frame class truth(long, lat) error(long, lat)')
        lines += [f'  {r.source} {r.class_name:<10} ({r.truth_longitudinal_m:6.2f}, '
                  f'{r.truth_lateral_m:6.2f}) ({r.longitudinal_error_m:6.2f}, '
                  f'{r.lateral_error_m:6.2f}) {STATUS_NAMES[r.status]}' for r in records]
    text = '\n'.join(lines)
    print(text, flush=True)
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        stem = f'ranging_{config.method}_{boxes.replace(" ", "_")}'
        (out / f'{stem}.txt').write_text(text + '\n')
        evaluation.plot_errors(kept, out / f'{stem}.png', title)
        print(f'wrote {out / stem}.txt and .png')
    return 0


def input_size(text):
    try:
        width, height = (int(v) for v in text.lower().split('x'))
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r}: expected WIDTHxHEIGHT, e.g. 1248x384')
    return width, height


def parse_args(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument('--kitti', help='KITTI object folder with image_2, label_2, calib')
    source.add_argument('--bag', help='bag (MCAP folder or file) with ground-truth objects')
    source.add_argument('--kitti-tracking', metavar='FOLDER',
                        help='KITTI tracking folder with label_02/ and calib/ (label boxes)')
    source.add_argument('--raw-drive', metavar='DRIVE',
                        help='KITTI raw drive folder (image_02, velodyne_points): detector '
                        'boxes against the lidar')
    parser.add_argument('--sequences', nargs='+', metavar='SEQ',
                        help='--kitti-tracking: only these sequences (e.g. 0001 0003)')
    parser.add_argument('--csv', help='--kitti-tracking: one row per labelled object')
    parser.add_argument('--image-size', type=input_size, metavar='WxH',
                        help='--kitti-tracking: image size (default: from the calibration)')
    parser.add_argument('--box-bottom', choices=('visible', 'near_face'),
                        help='override what box bottoms are (default: near_face for label '
                        "boxes, the params file's for detector boxes)")
    parser.add_argument('--no-pitch', action='store_true',
                        help='calibrated pitch instead of the per-frame estimate')
    parser.add_argument('--cache', default=None,
                        help='--raw-drive: folder caching the detections (JSON)')
    parser.add_argument('--boxes', choices=('labels', 'detector'), default='detector',
                        help="range the truth boxes (oracle) or the detector's boxes")
    parser.add_argument('--detector-input', type=input_size, metavar='WxH',
                        help="detector network input (default: the detector's, 640x192)")
    parser.add_argument('--method', choices=('fused', 'road_plane'),
                        help="override the params file's method")
    parser.add_argument('--params', default=str(PARAMS_FILE),
                        help='ROS parameters YAML with a ranging: section')
    parser.add_argument('--max-distance-m', type=float, default=50.0)
    parser.add_argument('--max-truncation', type=float, default=0.0,
                        help='objects truncated more than this are left out')
    parser.add_argument('--out', help='folder for the table (.txt) and the plot (.png)')
    parser.add_argument('--per-object', action='store_true', help='also list every match')
    parser.add_argument('--image-topic', default='/camera/image_raw')
    parser.add_argument('--camera-info-topic', default='/camera/camera_info')
    parser.add_argument('--ground-truth-topic', default='/ground_truth/objects')
    return parser.parse_args(argv)


def main(argv=None):
    args = parse_args(argv)
    try:
        return run(args)
    except (FileNotFoundError, ValueError) as error:  # KittiFormatError is a ValueError
        print(f'safedrive-eval-ranging: {error}', file=sys.stderr)
        return 2


if __name__ == '__main__':
    sys.exit(main())
