# SPDX-License-Identifier: Apache-2.0
"""Real tracks: the tracker on KITTI tracking sequence 0003 (144 frames, 9 objects).

The full table (sequences 0000-0010) is `safedrive-eval-tracker --kitti-tracking`; this
keeps one short sequence in the suite. Floors: the tracker before issue 16 scored MOTA
0.75, IDF1 0.86 and 0.19 false positives per match on the true positions here (tracks
coasting outside the camera's view, a 3-frame confirmation).
"""
import csv

import pytest
from safedrive_eval.tracker import kitti_tracking
from safedrive_eval.tracker.report import main


@pytest.fixture(scope='module')
def folder(kitti_dir):
    return kitti_dir / 'tracking' / 'training'


@pytest.fixture(scope='module')
def rows(folder):
    summaries = kitti_tracking.evaluate(folder, ['0003'], methods=('kalman', 'euclidean'))
    return {(s.name, s.input_kind, s.method): s.row for s in summaries}


def test_true_positions_are_tracked_with_few_errors(rows):
    row = rows['0003', 'truth', 'kalman']
    assert row['frames'] == 144 and row['objects'] == 9
    assert row['MOTA'] >= 0.88, row
    assert row['IDF1'] >= 0.93, row
    assert row['id_sw'] <= 1 and row['false_tracks'] == 0, row
    assert row['FP/match'] <= 0.08, row
    assert row['confirm_median_s'] <= 0.1 + 1e-9        # confirmed on the second frame
    assert row['vy_rmse'] < 0.5, row


def test_ranged_label_boxes_and_the_totals_are_reported(rows):
    ranged = rows['0003', 'ranged', 'kalman']
    # Ranging errors of several metres at 20-50 m dominate here; the tracker still keeps
    # the identities of what it matches.
    assert ranged['id_sw'] <= 2, ranged
    assert ranged['MOTA'] > rows['0003', 'ranged', 'euclidean']['MOTA'] - 0.05
    assert rows['all', 'truth', 'kalman']['frames'] == 144


def test_cli_writes_every_published_track(folder, tmp_path, capsys):
    out = tmp_path / 'tracks.csv'
    assert main(['--kitti-tracking', str(folder), '--sequences', '0003', '--inputs', 'truth',
                 '--methods', 'kalman', '--tracks-csv', str(out)]) == 0
    table = capsys.readouterr().out
    assert 'MOTA' in table and '0003' in table
    with out.open() as stream:
        lines = list(csv.DictReader(stream))
    assert set(kitti_tracking.TRACK_COLUMNS) <= set(lines[0])
    assert {line['sequence'] for line in lines} == {'0003'}
    assert all(line['state'] in ('1', '2') for line in lines)      # published only
    assert len(lines) >= 361                                       # the matches at least


def test_cli_names_a_folder_that_is_not_kitti_tracking(tmp_path, capsys):
    assert main(['--kitti-tracking', str(tmp_path)]) == 2
    assert 'label_02' in capsys.readouterr().err
