# SPDX-License-Identifier: Apache-2.0
"""Real data: KITTI drive 0052 through ranging, tracker and danger cores, default profile.

The ego car creeps at 0-2.4 m/s (lidar-derived /vehicle/twist of the sample bag) behind a
car 4.5-6.2 m ahead, between parked trucks and cars; nothing warrants more than a level-1
warning. The default profile once gave level 3 and EBA here (README, real data). Two
detector inputs of the same drive: the bag's JPEG images (what the graph sees) and the raw
PNG frames of ../shared/kitti; their boxes differ by a few pixels, and so do the artefacts.
Detections are cached in .cache (the detector is the slow part); stamps, camera_info and
ego speed come from the bag for both.
"""
from dataclasses import replace
from pathlib import Path

import pytest
from safedrive_danger.levels import LEVEL_1
from safedrive_eval.danger.kitti_replay import frame_table, level_counts, read_bag, replay, summary
from safedrive_eval.tracker.kitti_check import detect_drive

REPO = Path(__file__).resolve().parents[3]
BAG = REPO / 'bags' / 'kitti_2011_09_26_drive_0052'
CACHE = REPO / '.cache'


@pytest.fixture(scope='module')
def bag_recording():
    return read_bag(BAG, CACHE / 'danger')


@pytest.fixture(params=['bag_jpeg', 'raw_png'])
def records(request, bag_recording, kitti_dir):
    recording = bag_recording
    if request.param == 'raw_png':
        drive = kitti_dir / 'raw' / '2011_09_26' / '2011_09_26_drive_0052_sync'
        recording = replace(bag_recording, boxes=detect_drive(drive, CACHE / 'tracker'))
    return replay(recording)


def test_default_profile_gives_no_false_warning_above_level_1(records):
    print('\n' + summary(records))
    print(frame_table(records, 'default'))
    assert len(records) == 78                                  # the whole drive
    assert max(r.ego_speed_mps for r in records) > 2.0         # the ego does move
    counts = level_counts(records, 'default')
    assert counts[4] == 0, f'EBA requested on drive 0052: {counts}'
    assert max(r.levels['default'] for r in records) <= LEVEL_1, counts
    # The lead car stays tracked and evaluated all along (not silenced by being ignored).
    assert all(r.worst['default'][0] is not None and r.worst['default'][0].danger > 0.0
               for r in records[5:])
