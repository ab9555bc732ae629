# SPDX-License-Identifier: Apache-2.0
"""Fixtures of the bag tool tests: real KITTI drives from ../shared/kitti and bags made
from them by the converter."""
from pathlib import Path
import shutil

import pytest
from safedrive_bag_tools.kitti2bag import ConversionOptions, convert_drive

DAY = Path('raw') / '2011_09_26'
DRIVE_0002 = DAY / '2011_09_26_drive_0002_sync'
DRIVE_0052 = DAY / '2011_09_26_drive_0052_sync'
CALIB_FILES = ('calib_cam_to_cam.txt', 'calib_velo_to_cam.txt', 'calib_imu_to_velo.txt')


@pytest.fixture(scope='session')
def drive_0002(kitti_dir):
    return kitti_dir / DRIVE_0002


def copy_drive(source_drive, target_root, skip=(), copy=()):
    """A drive beside its calibration under target_root, files linked to the originals.

    skip: paths (relative to the drive) left out; copy: paths copied instead of linked
    (so a test may damage them).
    """
    day = Path(target_root) / source_drive.parent.name
    drive = day / source_drive.name
    day.mkdir(parents=True, exist_ok=True)
    for name in CALIB_FILES:
        (day / name).symlink_to(source_drive.parent / name)
    for path in sorted(source_drive.rglob('*')):
        relative = path.relative_to(source_drive)
        if path.is_dir() or any(relative.is_relative_to(s) for s in skip):
            continue
        (drive / relative).parent.mkdir(parents=True, exist_ok=True)
        if any(relative == Path(c) for c in copy):
            shutil.copyfile(path, drive / relative)
        else:
            (drive / relative).symlink_to(path)
    return drive


@pytest.fixture
def drive_copy(drive_0002, tmp_path):
    """Factory: a linked copy of drive 0002 that a test can change."""
    def make(skip=(), copy=()):
        return copy_drive(drive_0002, tmp_path / 'kitti', skip, copy)
    return make


@pytest.fixture(scope='session')
def bag_0002(drive_0002, tmp_path_factory):
    """Drive 0002 as raw rgb8 images + camera_info + oxts twist and fix (no lidar)."""
    bag = tmp_path_factory.mktemp('bags') / 'drive_0002'
    convert_drive(drive_0002, bag, ConversionOptions(progress=False))
    return bag
