# SPDX-License-Identifier: Apache-2.0
"""Real data: the lead car of KITTI raw drive 0052 keeps one track id through the drive."""
from pathlib import Path

import pytest
from safedrive_eval.tracker.kitti_check import (
    detect_drive, lead_car_ids, lead_car_report, range_drive)

# Detections are cached here between runs (the detector is the slow part); .cache is ignored.
CACHE = Path(__file__).resolve().parents[3] / '.cache' / 'tracker'


@pytest.fixture(scope='module')
def drive_0052(kitti_dir):
    drive = kitti_dir / 'raw' / '2011_09_26' / '2011_09_26_drive_0052_sync'
    return drive, range_drive(drive, detect_drive(drive, CACHE))


def test_lead_car_keeps_one_id_under_the_default_method(drive_0052):
    drive, ranged = drive_0052
    print('\n' + lead_car_report(drive, CACHE))
    assert len(ranged) == 78                                  # the whole drive
    result = lead_car_ids(ranged, 'kalman')
    assert result.lead_detected >= 70
    assert result.lead_tracked == result.lead_detected
    assert len(result.ids) == 1
    # Ego closes slowly on it: a few metres ahead, a small relative speed. From frame 22
    # the box is cut by the image bottom and ranging measures it from its size (2.8 m at
    # the end; the old road-cue bound said 4.5 m).
    assert 2.0 < result.last_range_m < result.first_range_m < 8.0
    assert abs(result.mean_velocity_mps) < 1.0
