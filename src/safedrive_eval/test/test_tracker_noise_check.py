# SPDX-License-Identifier: Apache-2.0
"""The tracker's measurement noise against real ranged label boxes (even sequences, where
the floor across the line of sight was chosen; about 4 s)."""
import numpy as np
from safedrive_eval.tracker import noise_check

EVEN = ['0000', '0002', '0004', '0006', '0008', '0010']


def test_real_errors_across_the_line_of_sight_are_within_the_model(kitti_dir):
    rows = noise_check.line_of_sight_errors(kitti_dir / 'tracking' / 'training', EVEN)
    assert len(rows) > 4000
    along_z = rows[:, 0] / rows[:, 1]
    across_z = rows[:, 2] / rows[:, 3]
    # Calibrated along the line of sight (ranging's sigma); across it the model must not
    # be the old 0.05 m floor: it gave 6.8 over all and 19.9 where the lateral sigma is
    # raised (511 boxes); the floor of ranging's own least lateral error gives 2.1 and 4.0.
    assert 0.5 < np.sqrt(np.mean(along_z ** 2)) < 2.0
    assert np.sqrt(np.mean(across_z ** 2)) < 4.0
    raised = rows[:, 4] > 0
    assert raised.sum() > 100
    assert np.sqrt(np.mean(across_z[raised] ** 2)) < 8.0


def test_cli_prints_the_table_and_names_a_wrong_folder(kitti_dir, tmp_path, capsys):
    folder = kitti_dir / 'tracking' / 'training'
    assert noise_check.main(['--kitti-tracking', str(folder), '--sequences', '0003']) == 0
    assert 'across the line of sight' in capsys.readouterr().out
    assert noise_check.main(['--kitti-tracking', str(tmp_path)]) == 2
    assert str(tmp_path) in capsys.readouterr().err
