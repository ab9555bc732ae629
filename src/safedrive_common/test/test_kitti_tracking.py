# SPDX-License-Identifier: Apache-2.0
"""KITTI tracking label reader on the real sequences in ../shared and on bad input."""
import pytest

from safedrive_common.kitti import KittiFormatError, read_tracking_labels, tracking_sequences


def test_reads_every_shared_sequence(kitti_dir):
    sequences = tracking_sequences(kitti_dir / 'tracking' / 'training')
    assert [s.name for s in sequences] == [f'{i:04d}' for i in range(11)]
    assert sum(len(s.frames()) for s in sequences) == 4146
    objects = sum(1 for s in sequences for t in s.labels if t.label.type != 'DontCare')
    assert objects == 17786
    first = sequences[0]
    assert first.calibration.P2[0, 0] == pytest.approx(721.5377)
    van = next(t for t in first.labels if t.track_id == 0)
    assert (van.frame, van.label.type) == (0, 'Van')
    assert van.label.location == pytest.approx((-4.552284, 1.858523, 13.410495))


def test_bad_input_names_the_file(tmp_path):
    bad = tmp_path / '0000.txt'
    bad.write_text('0 1 Car 0 0\n')
    with pytest.raises(KittiFormatError, match='0000.txt:1: 5 fields'):
        read_tracking_labels(bad)
    with pytest.raises(KittiFormatError, match='not a KITTI tracking folder'):
        tracking_sequences(tmp_path)
