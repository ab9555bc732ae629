# SPDX-License-Identifier: Apache-2.0
"""Real-data check: how many track ids does the lead car of a KITTI raw drive get?

Pipeline per frame, as in the graph but without DDS: the detector core (YOLOv4-tiny,
safedrive_detect) -> the ranging core with the ranging node's parameters and the day's
P_rect_02 -> tracker. The raw drive 0052 has no timestamps.txt, so frames are stamped at the
nominal KITTI period, and no oxts, so no ego speed.

The lead car is found from image evidence alone, not from the tracker: in each frame, the
nearest Car detection whose box spans the principal point's column and whose range is
usable (OK, or cut off by the image bottom or side). The check counts the distinct
track ids that the lead car's detection updated.

Detections are cached per drive (JSON, keyed by the model file) because the detector takes
most of the time and does not change between tracker runs.
"""
from dataclasses import asdict, dataclass
import json
from pathlib import Path

from safedrive_common.kitti import read_raw_camera_calibration
from safedrive_common.scenarios import (
    Measurement, STATUS_CUT_OFF_BOTTOM, STATUS_OK, STATUS_TRUNCATED_SIDE)
from safedrive_tracker.core import make_tracker, STATE_TENTATIVE, TrackerConfig

NOMINAL_PERIOD_S = 0.1035   # KITTI raw camera period when timestamps.txt is missing
LEAD_STATUSES = (STATUS_OK, STATUS_CUT_OFF_BOTTOM, STATUS_TRUNCATED_SIDE)


@dataclass
class Box:
    class_name: str
    score: float
    x1: float
    y1: float
    x2: float
    y2: float


def drive_images(drive_dir):
    images = sorted((Path(drive_dir) / 'image_02' / 'data').glob('*.png'))
    if not images:
        raise FileNotFoundError(f'{drive_dir}: no image_02/data/*.png')
    return images


def detect_drive(drive_dir, cache_dir=None):
    """Per frame, the detector's boxes; read from / written to `cache_dir` when given."""
    import cv2
    from safedrive_detect.detector import Detector, DetectorConfig

    detector = Detector(DetectorConfig())
    key = {'model': str(detector.model_path), 'config': asdict(detector.config)}
    cache = None
    if cache_dir is not None:
        cache = Path(cache_dir) / f'{Path(drive_dir).name}_detections.json'
        if cache.is_file():
            stored = json.loads(cache.read_text())
            if stored.get('key') == key:
                return [[Box(**b) for b in frame] for frame in stored['frames']]
    frames = []
    for path in drive_images(drive_dir):
        rgb = cv2.imread(str(path), cv2.IMREAD_COLOR)[..., ::-1]
        frames.append([Box(d.class_name, float(d.score), float(d.x1), float(d.y1),
                           float(d.x2), float(d.y2)) for d in detector.detect(rgb)])
    if cache is not None:
        cache.parent.mkdir(parents=True, exist_ok=True)
        cache.write_text(json.dumps({'key': key,
                                     'frames': [[asdict(b) for b in f] for f in frames]}))
    return frames


def range_drive(drive_dir, detections):
    """Per frame, (Measurement list, lead car Measurement or None)."""
    import numpy as np
    from safedrive_ranging.camera_model import CameraModel
    from safedrive_ranging.ranging import range_boxes
    from safedrive_ranging.settings import from_values, load_params_file

    calibration = read_raw_camera_calibration(
        Path(drive_dir).parent / 'calib_cam_to_cam.txt')
    mount, config = from_values(load_params_file())
    camera = CameraModel(calibration.P_rect, mount, (calibration.width, calibration.height))
    principal_x = calibration.P_rect[0, 2]
    result = []
    for boxes in detections:
        corners = np.array([[b.x1, b.y1, b.x2, b.y2] for b in boxes]).reshape(-1, 4)
        ranged = range_boxes(camera, corners, [b.class_name for b in boxes], config)
        nan = np.full(len(boxes), np.nan)
        long_std = getattr(ranged, 'longitudinal_std_m', None)
        lat_std = getattr(ranged, 'lateral_std_m', None)
        width = getattr(ranged, 'width_m', None)
        measurements = [Measurement(
            b.class_name, float(ranged.longitudinal_m[i]), float(ranged.lateral_m[i]),
            int(ranged.status[i]),
            longitudinal_std_m=float((nan if long_std is None else long_std)[i]),
            lateral_std_m=float((nan if lat_std is None else lat_std)[i]),
            width_m=float((nan if width is None else width)[i]), source=b)
            for i, b in enumerate(boxes)]
        # The lead car close up is cut by the image bottom: ranging then measures it from
        # its size (CUT_OFF_BOTTOM), still the lead car.
        candidates = [m for m in measurements if m.class_name == 'Car'
                      and m.status in LEAD_STATUSES
                      and m.source.x1 < principal_x < m.source.x2]
        lead = min(candidates, key=lambda m: m.longitudinal_m, default=None)
        result.append((measurements, lead))
    return result


@dataclass
class LeadCarResult:
    method: str
    frames: int
    lead_detected: int       # frames with a lead car detection
    lead_tracked: int        # ... of which the tracker put on a track
    ids: list                # distinct track ids of the lead car, in order of appearance
    first_range_m: float
    last_range_m: float
    mean_velocity_mps: float  # the lead car track's relative velocity, second half
    published_ids: int       # distinct ids of all non-tentative tracks over the drive


def lead_car_ids(ranged_frames, method, period_s=NOMINAL_PERIOD_S):
    tracker = make_tracker(TrackerConfig(method=method))
    ids, velocities, ranges, tracked = [], [], [], 0
    published = set()
    for index, (measurements, lead) in enumerate(ranged_frames):
        estimates = tracker.update(index * period_s, measurements)
        published |= {e.id for e in estimates if e.state != STATE_TENTATIVE}
        if lead is None:
            continue
        ranges.append(lead.longitudinal_m)
        track = next((e for e in estimates if e.missed_frames == 0
                      and e.last_measurement is lead), None)
        if track is None:
            continue
        tracked += 1
        if track.id not in ids:
            ids.append(track.id)
        if index >= len(ranged_frames) // 2:
            velocities.append(track.velocity_longitudinal_mps)
    return LeadCarResult(
        method=method, frames=len(ranged_frames),
        lead_detected=sum(lead is not None for _, lead in ranged_frames),
        lead_tracked=tracked, ids=ids, first_range_m=ranges[0] if ranges else float('nan'),
        last_range_m=ranges[-1] if ranges else float('nan'),
        mean_velocity_mps=sum(velocities) / len(velocities) if velocities else float('nan'),
        published_ids=len(published))


def lead_car_report(drive_dir, cache_dir=None):
    ranged = range_drive(drive_dir, detect_drive(drive_dir, cache_dir))
    lines = [f'Lead car on {Path(drive_dir).name} ({len(ranged)} frames, YOLOv4-tiny + '
             'fused ranging, nominal 0.1035 s period, no ego speed)',
             'method     frames_with_lead  tracked  lead_ids  range_first_last_m  '
             'vx_second_half_mps  all_published_ids']
    for method in ('euclidean', 'kalman'):
        r = lead_car_ids(ranged, method)
        lines.append(f'{r.method:9s}  {r.lead_detected:16d}  {r.lead_tracked:7d}  '
                     f'{len(r.ids):8d}  {r.first_range_m:8.1f} {r.last_range_m:8.1f}  '
                     f'{r.mean_velocity_mps:18.2f}  {r.published_ids:17d}')
    return '\n'.join(lines)
