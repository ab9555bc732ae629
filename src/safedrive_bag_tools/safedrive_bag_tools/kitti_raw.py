# SPDX-License-Identifier: Apache-2.0
"""Readers for the files of one KITTI raw synced+rectified drive (no ROS).

Layout and formats: ../shared/kitti/README.md. Every reader raises KittiFormatError (from
safedrive_common.kitti) naming the file and what was expected; nothing half-parsed is
returned. Calibration lives in safedrive_common.kitti.
"""
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
import re

import cv2
import numpy as np
from safedrive_common.kitti import KittiFormatError

# KITTI raw runs at about 10 Hz; this is the nominal camera period the shared README gives
# for drives whose timestamps.txt is missing.
NOMINAL_PERIOD_S = 0.1035

# oxts/data/*.txt field indices (README order; the stock dataformat.txt mislabels one).
OXTS_FIELDS = ('lat', 'lon', 'alt', 'roll', 'pitch', 'yaw', 'vn', 've', 'vf', 'vl', 'vu',
               'ax', 'ay', 'az', 'af', 'al', 'au', 'wx', 'wy', 'wz', 'wf', 'wl', 'wu',
               'pos_accuracy', 'vel_accuracy', 'navstat', 'numsats', 'posmode', 'velmode',
               'orimode')
_FRAME_NAME = re.compile(r'^\d{10}$')
_TIMESTAMP = re.compile(r'^(\d{4}-\d\d-\d\d \d\d:\d\d:\d\d)(?:\.(\d{1,9}))?$')
_DRIVE_DATE = re.compile(r'(\d{4})_(\d\d)_(\d\d)_drive_\d{4}')


@dataclass
class DriveLayout:
    """Where the files of one drive are; optional parts are None when absent."""

    drive_dir: Path
    calib_cam_to_cam: Path
    calib_velo_to_cam: Path
    calib_imu_to_velo: Path
    frames: list                     # frame indices, sorted, from image_02/data/*.png
    missing_frames: list = ()        # frames the drive has (0..last) without their .png
    image_timestamps: Path = None
    oxts_dir: Path = None
    velodyne_dir: Path = None
    velodyne_timestamps: Path = None
    tracklets: Path = None

    def image_path(self, frame):
        return self.drive_dir / 'image_02' / 'data' / f'{frame:010d}.png'

    def oxts_path(self, frame):
        return self.oxts_dir / 'data' / f'{frame:010d}.txt'

    def velodyne_path(self, frame):
        return self.velodyne_dir / 'data' / f'{frame:010d}.bin'


def _existing(path):
    return path if path.is_file() else None


def find_drive(drive_dir):
    """Inspect a drive folder (…/2011_09_26/2011_09_26_drive_0002_sync)."""
    drive_dir = Path(drive_dir)
    image_dir = drive_dir / 'image_02' / 'data'
    if not image_dir.is_dir():
        raise KittiFormatError(f'{image_dir}: folder not found (a KITTI raw synced drive has '
                               'image_02/data/*.png)')
    frames = []
    for path in image_dir.glob('*.png'):
        if not _FRAME_NAME.match(path.stem):
            raise KittiFormatError(f'{path}: expected a 10-digit frame number as file name')
        frames.append(int(path.stem))
    if not frames:
        raise KittiFormatError(f'{image_dir}: no .png images')
    day_dir = drive_dir.parent
    oxts_dir = drive_dir / 'oxts'
    velodyne_dir = drive_dir / 'velodyne_points'
    return DriveLayout(
        drive_dir=drive_dir,
        calib_cam_to_cam=day_dir / 'calib_cam_to_cam.txt',
        calib_velo_to_cam=day_dir / 'calib_velo_to_cam.txt',
        calib_imu_to_velo=day_dir / 'calib_imu_to_velo.txt',
        frames=sorted(frames),
        missing_frames=missing_frames(frames),
        image_timestamps=_existing(drive_dir / 'image_02' / 'timestamps.txt'),
        oxts_dir=oxts_dir if (oxts_dir / 'data').is_dir() else None,
        velodyne_dir=velodyne_dir if (velodyne_dir / 'data').is_dir() else None,
        velodyne_timestamps=_existing(velodyne_dir / 'timestamps.txt'),
        tracklets=_existing(drive_dir / 'tracklet_labels.xml'))


def missing_frames(frames):
    """Frames a drive has but no image of: the gaps in 0..last frame.

    A synced drive numbers its frames from 0 without gaps. Images missing at the end cannot
    be told from a shorter drive (timestamps.txt may list more frames than were shipped,
    as in the shared extract of drive 0002), so only gaps up to the last image count.
    """
    return sorted(set(range(max(frames) + 1)) - set(frames))


def parse_timestamp(text):
    """'2011-09-26 13:02:44.327963904' -> integer ns since the epoch (read as UTC)."""
    match = _TIMESTAMP.match(text.strip())
    if not match:
        raise ValueError(f'{text.strip()!r} is not "YYYY-MM-DD hh:mm:ss.fffffffff"')
    seconds = datetime.strptime(match.group(1), '%Y-%m-%d %H:%M:%S')
    seconds = int(seconds.replace(tzinfo=timezone.utc).timestamp())
    fraction = (match.group(2) or '').ljust(9, '0')
    return seconds * 1_000_000_000 + int(fraction)


def read_timestamps(path, frames):
    """Stamps (ns) of `frames` from a timestamps.txt whose line i belongs to frame i."""
    path = Path(path)
    lines = path.read_text().splitlines()
    stamps = []
    for frame in frames:
        if frame >= len(lines) or not lines[frame].strip():
            raise KittiFormatError(
                f'{path}: {len(lines)} lines; frame {frame} needs line {frame + 1}')
        try:
            stamps.append(parse_timestamp(lines[frame]))
        except ValueError as error:
            raise KittiFormatError(f'{path}:{frame + 1}: {error}') from None
    return stamps


def nominal_start_ns(drive_dir):
    """Start of the nominal time line of a drive without timestamps: its date at 00:00 UTC.

    The time of day is unknown, so nothing pretends to know it; 0 (the epoch) is avoided
    because much ROS code reads a zero stamp as 'unset'.
    """
    match = _DRIVE_DATE.search(Path(drive_dir).resolve().name)
    if not match:
        return 1_000_000_000 * 86400  # 1970-01-02: still clearly not a real time of day
    year, month, day = (int(g) for g in match.groups())
    return int(datetime(year, month, day, tzinfo=timezone.utc).timestamp()) * 1_000_000_000


def nominal_stamps(frames, start_ns, period_s=NOMINAL_PERIOD_S):
    return [start_ns + int(round(frame * period_s * 1e9)) for frame in frames]


def read_oxts(path):
    """One oxts/data/*.txt -> {field name: float}, 30 fields by index."""
    path = Path(path)
    if not path.is_file():
        raise KittiFormatError(f'{path}: oxts file not found')
    fields = path.read_text().split()
    if len(fields) != len(OXTS_FIELDS):
        raise KittiFormatError(
            f'{path}: {len(fields)} values; an oxts line has {len(OXTS_FIELDS)}')
    try:
        values = [float(v) for v in fields]
    except ValueError as error:
        raise KittiFormatError(f'{path}: {error}') from None
    return dict(zip(OXTS_FIELDS, values))


def read_png_rgb(path, width=None, height=None):
    """(file bytes, (H, W, 3) RGB uint8) of a PNG, checked to decode at the expected size."""
    path = Path(path)
    if not path.is_file():
        raise KittiFormatError(f'{path}: image not found')
    data = path.read_bytes()
    bgr = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
    if bgr is None:
        raise KittiFormatError(f'{path}: not a readable PNG image ({len(data)} bytes)')
    if width is not None and (bgr.shape[1], bgr.shape[0]) != (width, height):
        raise KittiFormatError(f'{path}: image is {bgr.shape[1]}x{bgr.shape[0]}; the '
                               f'calibration says {width}x{height}')
    return data, cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def read_velodyne(path):
    """velodyne_points/data/*.bin -> (N, 4) float32 x, y, z, reflectance (velodyne frame)."""
    path = Path(path)
    if not path.is_file():
        raise KittiFormatError(f'{path}: velodyne scan not found')
    size = path.stat().st_size
    if size == 0 or size % 16:
        raise KittiFormatError(
            f'{path}: {size} bytes; a scan is N x 4 float32 (a multiple of 16 bytes)')
    return np.fromfile(path, dtype=np.float32).reshape(-1, 4)
