# SPDX-License-Identifier: Apache-2.0
"""The evaluation on real KITTI images: drive 0002 against oxts, the tool end to end."""
from pathlib import Path

import numpy as np
import pytest

from safedrive_egomotion.egomotion import EgoMotionConfig
from safedrive_eval.egomotion import eval_tool, evaluation

REPO = Path(__file__).resolve().parents[3]
DRIVE = Path('raw') / '2011_09_26' / '2011_09_26_drive_0002_sync'


def test_drive_0002_speed_against_oxts(kitti_dir):
    frames = list(evaluation.kitti_raw_frames(kitti_dir / DRIVE))
    assert len(frames) == 10
    assert frames[1].stamp_s - frames[0].stamp_s == pytest.approx(0.1031, abs=1e-3)
    result = evaluation.evaluate('0002', frames, EgoMotionConfig())
    summary = evaluation.summarise(result)
    assert summary.pairs == 9 and summary.valid == 9
    assert 8.5 < summary.mean_reference_mps < 9.1
    # README figure: 3.3 % (with the detector). The check allows some room (2 cores,
    # other helpers' changes), but a broken scale or pitch is far beyond 6 %.
    assert summary.percent_of_reference < 6.0
    assert summary.false_standstill == 0


def test_summary_counts_standstill_agreement():
    from safedrive_egomotion.egomotion import EgoMotionEstimate
    e = evaluation.Evaluation('toy')
    rows = [(0.0, False, True, np.nan), (0.05, True, True, 0.0), (0.1, True, True, 0.0),
            (1.0, True, False, 1.2), (1.0, True, True, 0.0), (2.0, False, False, np.nan)]
    for reference, valid, still, speed in rows:
        e.results.append(evaluation.FrameResult(0.0, reference, EgoMotionEstimate(
            0.0, valid, standstill=still, speed_mps=speed), 1.0))
    s = evaluation.summarise(e, stopped_below_mps=0.2)
    assert (s.pairs, s.valid, s.stopped_reference, s.stopped_detected, s.false_standstill) \
        == (5, 4, 2, 2, 1)
    assert s.mean_abs_error_mps == pytest.approx((0.05 + 0.1 + 0.2 + 1.0) / 4)


def test_tool_writes_the_table_and_the_plot(kitti_dir, tmp_path):
    bag = REPO / 'bags' / 'kitti_2011_09_26_drive_0052'
    code = eval_tool.main(['--kitti', str(kitti_dir), '--bag', str(bag), '--no-detector',
                           '--out', str(tmp_path)])
    assert code == 0
    table = (tmp_path / 'egomotion_eval.md').read_text()
    assert 'drive_0002' in table and 'kitti_2011_09_26_drive_0052' in table
    assert '| 77 |' in table and '| 9 |' in table
    assert (tmp_path / 'egomotion_speed.png').stat().st_size > 10_000


def test_tool_names_a_missing_drive(tmp_path, capsys):
    assert eval_tool.main(['--kitti', str(tmp_path), '--no-detector',
                           '--out', str(tmp_path)]) == 2
    assert 'image_02' in capsys.readouterr().err
