# SPDX-License-Identifier: Apache-2.0
"""Readers for the KITTI files safedrive uses (calibration and object labels).

Formats: see ../shared/kitti/README.md. Every reader raises KittiFormatError naming the
file and what was expected, never returns half-parsed data.
"""
from dataclasses import dataclass
from pathlib import Path

import numpy as np

# The KITTI recording car's camera mount, as every package assumes it. Height: the KITTI
# setup (shared/kitti/README.md). Camera to front bumper: KITTI does not publish it; an
# estimate for the VW Passat B6 with roof-rack cameras. Ranging, ground truth and the
# sample bag all use these values, so their distances agree.
CAMERA_HEIGHT_M = 1.65
CAMERA_TO_BUMPER_M = 1.65

# KITTI classes that danger evaluation knows (Person_sitting counts as Pedestrian).
KITTI_CLASSES = ('Car', 'Van', 'Truck', 'Tram', 'Misc', 'Pedestrian', 'Cyclist')


class KittiFormatError(ValueError):
    """A KITTI file that is missing, truncated or malformed."""


def read_calib_file(path):
    """`key: v1 v2 ...` lines -> {key: float array}; non-numeric lines (calib_time) skipped."""
    path = Path(path)
    if not path.is_file():
        raise KittiFormatError(f'{path}: calibration file not found')
    values = {}
    for number, line in enumerate(path.read_text().splitlines(), 1):
        if ':' not in line:
            continue
        key, _, text = line.partition(':')
        try:
            values[key.strip()] = np.array([float(v) for v in text.split()])
        except ValueError:
            if key.strip() != 'calib_time':
                raise KittiFormatError(f'{path}:{number}: non-numeric values for {key!r}')
    return values


def _matrix(calib, key, shape, path):
    if key not in calib:
        raise KittiFormatError(f'{path}: no {key} entry')
    data = calib[key]
    if data.size != shape[0] * shape[1]:
        raise KittiFormatError(
            f'{path}: {key} has {data.size} values; expected {shape[0] * shape[1]}')
    return data.reshape(shape)


@dataclass
class RawCameraCalibration:
    """Left colour camera (cam 2) of a KITTI raw day, rectified."""

    P_rect: np.ndarray      # 3x4 projection of the rectified camera 2
    R_rect: np.ndarray      # 3x3 rectifying rotation of the reference camera 0
    width: int
    height: int


def read_raw_camera_calibration(calib_cam_to_cam, camera=2):
    path = Path(calib_cam_to_cam)
    calib = read_calib_file(path)
    size = _matrix(calib, f'S_rect_{camera:02d}', (1, 2), path)[0]
    return RawCameraCalibration(
        P_rect=_matrix(calib, f'P_rect_{camera:02d}', (3, 4), path),
        R_rect=_matrix(calib, 'R_rect_00', (3, 3), path),
        width=int(round(size[0])), height=int(round(size[1])))


@dataclass
class ObjectCalibration:
    """Calibration of one KITTI object-benchmark frame."""

    P2: np.ndarray              # 3x4 projection of the left colour camera
    R0_rect: np.ndarray         # 3x3
    Tr_velo_to_cam: np.ndarray  # 3x4


def read_object_calibration(path):
    path = Path(path)
    calib = read_calib_file(path)
    return ObjectCalibration(
        P2=_matrix(calib, 'P2', (3, 4), path),
        R0_rect=_matrix(calib, 'R0_rect', (3, 3), path),
        Tr_velo_to_cam=_matrix(calib, 'Tr_velo_to_cam', (3, 4), path))


@dataclass
class ObjectLabel:
    """One line of a KITTI label_2 file."""

    type: str
    truncated: float
    occluded: int
    alpha: float
    box: tuple               # (x1, y1, x2, y2) pixels
    dimensions: tuple        # (h, w, l) metres
    location: tuple          # (x, y, z) bottom centre in the rectified camera frame, metres
    rotation_y: float        # yaw about camera y, radians

    @property
    def box_height_px(self):
        return self.box[3] - self.box[1]


def read_object_labels(path):
    path = Path(path)
    if not path.is_file():
        raise KittiFormatError(f'{path}: label file not found')
    labels = []
    for number, line in enumerate(path.read_text().splitlines(), 1):
        fields = line.split()
        if not fields:
            continue
        if len(fields) < 15:
            raise KittiFormatError(
                f'{path}:{number}: {len(fields)} fields; a label line has 15')
        try:
            v = [float(x) for x in fields[1:15]]
        except ValueError as error:
            raise KittiFormatError(f'{path}:{number}: {error}') from None
        labels.append(ObjectLabel(
            type=fields[0], truncated=v[0], occluded=int(v[1]), alpha=v[2],
            box=tuple(v[3:7]), dimensions=tuple(v[7:10]), location=tuple(v[10:13]),
            rotation_y=v[13]))
    return labels


@dataclass
class TrackingLabel:
    """One line of a KITTI tracking label_02 file: frame, track id and an object label."""

    frame: int
    track_id: int            # -1 for DontCare
    label: ObjectLabel


def read_tracking_labels(path):
    """All lines of one sequence's label_02/<seq>.txt, in file order."""
    path = Path(path)
    if not path.is_file():
        raise KittiFormatError(f'{path}: tracking label file not found')
    labels = []
    for number, line in enumerate(path.read_text().splitlines(), 1):
        fields = line.split()
        if not fields:
            continue
        if len(fields) < 17:
            raise KittiFormatError(
                f'{path}:{number}: {len(fields)} fields; a tracking label line has 17')
        try:
            frame, track_id = int(fields[0]), int(fields[1])
            v = [float(x) for x in fields[3:17]]
        except ValueError as error:
            raise KittiFormatError(f'{path}:{number}: {error}') from None
        labels.append(TrackingLabel(frame, track_id, ObjectLabel(
            type=fields[2], truncated=v[0], occluded=int(v[1]), alpha=v[2],
            box=tuple(v[3:7]), dimensions=tuple(v[7:10]), location=tuple(v[10:13]),
            rotation_y=v[13])))
    return labels


@dataclass
class TrackingSequence:
    """One sequence of a folder in the KITTI tracking layout (label_02/ + calib/)."""

    name: str                 # e.g. '0004'
    calibration: ObjectCalibration
    labels: list              # list[TrackingLabel], file order

    def frames(self):
        """{frame: [TrackingLabel, ...]} over every frame from 0 to the last labelled one."""
        last = max((label.frame for label in self.labels), default=-1)
        by_frame = {frame: [] for frame in range(last + 1)}
        for label in self.labels:
            by_frame[label.frame].append(label)
        return by_frame


def tracking_sequences(folder, names=None):
    """The sequences of a KITTI tracking folder (`training/` with label_02/ and calib/).

    `names` selects sequences ('0004', ...); by default every label file that has a
    calibration. The tracking calib files name the colour camera's projection P2, like the
    object benchmark's, so they read with read_object_calibration.
    """
    folder = Path(folder)
    label_dir, calib_dir = folder / 'label_02', folder / 'calib'
    if not label_dir.is_dir() or not calib_dir.is_dir():
        raise KittiFormatError(
            f'{folder}: not a KITTI tracking folder (expected label_02/ and calib/ in it)')
    available = sorted(p.stem for p in label_dir.glob('*.txt'))
    chosen = available if names is None else [str(n) for n in names]
    missing = [n for n in chosen if n not in available]
    if missing:
        raise KittiFormatError(f'{label_dir}: no label file for sequence(s) {missing}')
    return [TrackingSequence(name, read_object_calibration(calib_dir / f'{name}.txt'),
                             read_tracking_labels(label_dir / f'{name}.txt'))
            for name in chosen]
