# SPDX-License-Identifier: Apache-2.0
"""Real-data replay: a recorded bag through detector, ranging, tracker and danger cores.

What the graph does with the sample bag (bags/kitti_2011_09_26_drive_0052), without DDS:
per camera frame the detector core (YOLOv4-tiny, safedrive_detect) on the bag's decoded
JPEG image, the ranging core with the ranging node's parameters and the bag's camera_info,
the default tracker with the ego speed of /vehicle/twist (per-object sigma and width from
ranging, field of view from camera_info, as the tracker node), and both danger profiles on the
same tracks. The ego speed of a frame is the twist stamped closest to it (the danger node's
rule), and only when within 0.5 s.

Detections are cached (JSON in `cache_dir`, keyed by the model, the detector settings and
the bag) because the detector is the slow part and does not change between runs.

    python -m safedrive_eval.danger.kitti_replay bags/kitti_2011_09_26_drive_0052 [--frames]
"""
import argparse
from collections import Counter
from dataclasses import asdict, dataclass, field
import json
import math
from pathlib import Path
import sys

import numpy as np
from safedrive_common.field_of_view import FieldOfView
from safedrive_common.scenarios import Measurement
from safedrive_danger.common import from_track
from safedrive_danger.config import DangerConfig
from safedrive_danger.core import DangerEvaluator
from safedrive_eval.tracker.kitti_check import Box     # the same boxes as the tracker's cache
from safedrive_tracker.core import make_tracker, TrackerConfig

MAX_EGO_SPEED_AGE_S = 0.5     # as the danger node's max_ego_speed_age_s
IMAGE_TOPIC = '/camera/image_raw/compressed'
INFO_TOPIC = '/camera/camera_info'
TWIST_TOPIC = '/vehicle/twist'


@dataclass
class Recording:
    """What the replay needs of a bag: camera, per-frame boxes, ego speeds."""

    P: np.ndarray                       # 3x4 camera matrix of camera_info
    image_size: tuple                   # (width, height) [px]
    stamps_s: list                      # camera frame stamps [s]
    boxes: list                         # per frame, list[Box]
    twists: list = field(default_factory=list)   # (stamp_s, speed_mps), sorted


def _stamp_s(msg):
    return int(msg.header.stamp.sec) + int(msg.header.stamp.nanosec) * 1e-9


def read_bag(bag_dir, cache_dir=None):
    """Recording of a bag: camera_info, twists, and the detector's boxes per image."""
    import cv2
    from rosbags.highlevel import AnyReader
    from safedrive_common.bag_types import typestore
    from safedrive_detect.detector import Detector, DetectorConfig

    bag_dir = Path(bag_dir)
    with AnyReader([bag_dir], default_typestore=typestore()) as reader:
        by_topic = {c.topic: c for c in reader.connections}
        for topic in (IMAGE_TOPIC, INFO_TOPIC, TWIST_TOPIC):
            if topic not in by_topic:
                raise ValueError(f'{bag_dir}: no topic {topic}')
        info, twists = None, []
        for connection, _, raw in reader.messages(
                connections=[by_topic[INFO_TOPIC], by_topic[TWIST_TOPIC]]):
            msg = reader.deserialize(raw, connection.msgtype)
            if connection.topic == INFO_TOPIC:
                info = info or msg
            else:
                twists.append((_stamp_s(msg), float(msg.twist.linear.x)))
        images = by_topic[IMAGE_TOPIC]
        detector = Detector(DetectorConfig())
        key = {'model': str(detector.model_path), 'config': asdict(detector.config),
               'bag': bag_dir.name, 'images': images.msgcount,
               'size': sum(p.stat().st_size for p in bag_dir.glob('*.mcap'))}
        cache = Path(cache_dir) / f'{bag_dir.name}_detections.json' if cache_dir else None
        stored = json.loads(cache.read_text()) if cache and cache.is_file() else {}
        if stored.get('key') == key:
            stamps = stored['stamps_s']
            boxes = [[Box(**b) for b in frame] for frame in stored['frames']]
        else:
            stamps, boxes = [], []
            for connection, _, raw in reader.messages(connections=[images]):
                msg = reader.deserialize(raw, connection.msgtype)
                bgr = cv2.imdecode(np.asarray(msg.data, np.uint8), cv2.IMREAD_COLOR)
                stamps.append(_stamp_s(msg))
                boxes.append([Box(d.class_name, float(d.score), float(d.x1), float(d.y1),
                                  float(d.x2), float(d.y2))
                              for d in detector.detect(np.ascontiguousarray(bgr[..., ::-1]))])
            if cache is not None:
                cache.parent.mkdir(parents=True, exist_ok=True)
                cache.write_text(json.dumps({'key': key, 'stamps_s': stamps, 'frames': [
                    [asdict(b) for b in frame] for frame in boxes]}))
    if info is None:
        raise ValueError(f'{bag_dir}: {INFO_TOPIC} has no messages')
    return Recording(P=np.asarray(info.p, float).reshape(3, 4),
                     image_size=(int(info.width), int(info.height)), stamps_s=stamps,
                     boxes=boxes, twists=sorted(twists))


def _camera(recording):
    """(CameraModel, RangingConfig) with the ranging node's parameter file."""
    from safedrive_ranging.camera_model import CameraModel
    from safedrive_ranging.settings import from_values, load_params_file

    mount, config = from_values(load_params_file())
    return CameraModel(recording.P, mount, recording.image_size), config


def field_of_view(recording):
    """The tracker's field of view from the bag's camera_info, as the tracker node sets
    it (safedrive_common.field_of_view; optical centre from the ranging mount)."""
    camera, config = _camera(recording)
    return FieldOfView.from_projection(camera.P, recording.image_size[0],
                                       camera.center_vehicle[:2], config.max_range_m)


def ranged_frames(recording):
    """Per frame, the Measurements of the ranging core (ranging node defaults), with the
    per-object sigma and width that RangedObject carries to the tracker node (a 0 or
    non-finite sigma is unknown to the tracker core, as in the node)."""
    from safedrive_ranging.ranging import range_boxes

    camera, config = _camera(recording)
    frames = []
    for boxes in recording.boxes:
        corners = np.array([[b.x1, b.y1, b.x2, b.y2] for b in boxes], float).reshape(-1, 4)
        ranged = range_boxes(camera, corners, [b.class_name for b in boxes], config)
        frames.append([Measurement(
            b.class_name, float(ranged.longitudinal_m[i]), float(ranged.lateral_m[i]),
            int(ranged.status[i]), longitudinal_std_m=float(ranged.longitudinal_std_m[i]),
            lateral_std_m=float(ranged.lateral_std_m[i]), width_m=float(ranged.width_m[i]),
            source=b) for i, b in enumerate(boxes)])
    return frames


def ego_speed_at(twists, stamp_s):
    """Speed of the twist stamped closest to `stamp_s`, or None beyond the age limit."""
    if not twists:
        return None
    stamp, speed = min(twists, key=lambda t: abs(t[0] - stamp_s))
    return speed if abs(stamp - stamp_s) <= MAX_EGO_SPEED_AGE_S else None


@dataclass
class FrameRecord:
    stamp_s: float
    ego_speed_mps: float
    levels: dict            # profile -> haptic level
    worst: dict             # profile -> (ObjectDanger or None, TrackedObject or None)


def replay(recording, tracker_config=None, profiles=('default', 'paper'),
           danger_configs=None):
    """Per frame: tracker once, every profile on its tracks; list[FrameRecord]."""
    tracker = make_tracker(tracker_config or TrackerConfig())
    if hasattr(tracker, 'set_field_of_view'):      # the kalman tracker (the default)
        tracker.set_field_of_view(field_of_view(recording))
    configs = danger_configs or {p: DangerConfig(profile=p).validate() for p in profiles}
    evaluators = {p: DangerEvaluator(c) for p, c in configs.items()}
    records = []
    for stamp, measurements in zip(recording.stamps_s, ranged_frames(recording)):
        speed = ego_speed_at(recording.twists, stamp)
        if speed is None:
            raise ValueError(f'no ego speed within {MAX_EGO_SPEED_AGE_S} s of {stamp:.3f}')
        objects = [from_track(e) for e in tracker.update(stamp, measurements, speed)]
        record = FrameRecord(stamp, speed, {}, {})
        for profile, evaluator in evaluators.items():
            frame = evaluator.evaluate(stamp, speed, objects)
            record.levels[profile] = frame.haptic_level
            worst = max(frame.objects, key=lambda r: r.danger, default=None)
            obj = next((o for o in objects if worst and o.track_id == worst.track_id), None)
            record.worst[profile] = (worst, obj)
        records.append(record)
    return records


def level_counts(records, profile):
    """{level: number of frames} (0-3, 4 = EBA)."""
    counts = Counter(r.levels[profile] for r in records)
    return {level: counts.get(level, 0) for level in range(5)}


def summary(records, profiles=('default', 'paper')):
    lines = [f'{len(records)} frames; frames per haptic level (0, 1, 2, 3, EBA):']
    for profile in profiles:
        counts = level_counts(records, profile)
        lines.append(f'  {profile:8s} ' + '  '.join(f'L{k}={v}' for k, v in counts.items()))
    return '\n'.join(lines)


def frame_table(records, profile='default'):
    lines = ['  t_s  ego_mps  level  id class       x_m    y_m   vx_mps (std)   vy_mps (std)'
             '     D  criterion  ttc_s']
    t0 = records[0].stamp_s if records else 0.0
    for r in records:
        worst, obj = r.worst[profile]
        line = f'{r.stamp_s - t0:5.2f}  {r.ego_speed_mps:7.2f}  {r.levels[profile]:5d}'
        if worst is not None and obj is not None:
            line += (f'  {worst.track_id:2d} {worst.class_name:10s} {obj.longitudinal_m:5.2f}'
                     f' {obj.lateral_m:6.2f} {obj.velocity_longitudinal_mps:6.2f} '
                     f'({obj.velocity_longitudinal_std_mps:4.2f}) '
                     f'{obj.velocity_lateral_mps:6.2f} ({obj.velocity_lateral_std_mps:4.2f})'
                     f' {worst.danger:5.2f}  {worst.criterion:9d}  '
                     f'{worst.ttc_s if math.isfinite(worst.ttc_s) else math.inf:5.2f}')
        lines.append(line)
    return '\n'.join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('bag', help='rosbag2 folder (e.g. bags/kitti_2011_09_26_drive_0052)')
    parser.add_argument('--cache', default='.cache/danger', help='detection cache folder')
    parser.add_argument('--frames', choices=('default', 'paper'),
                        help='also print the per-frame table of this profile')
    args = parser.parse_args(argv)
    records = replay(read_bag(args.bag, args.cache))
    print(summary(records))
    if args.frames:
        print(frame_table(records, args.frames))
    return 0


if __name__ == '__main__':
    sys.exit(main())
