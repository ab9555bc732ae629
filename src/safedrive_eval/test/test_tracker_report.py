# SPDX-License-Identifier: Apache-2.0
"""safedrive-eval-tracker on the synthetic tracker scenarios: both methods, every scenario."""
from safedrive_common.scenarios import TRACKER_SCENARIOS
from safedrive_eval.tracker import report


def test_report_lists_both_methods_for_every_scenario(capsys, tmp_path):
    assert report.main(['--seeds', '2', '--out', str(tmp_path / 'report.txt')]) == 0
    rows = [line.split() for line in capsys.readouterr().out.splitlines()]
    pairs = {(row[0], row[1]) for row in rows if len(row) == len(report.COLUMNS)}
    assert pairs >= {(name, method) for name in TRACKER_SCENARIOS
                     for method in ('euclidean', 'kalman')}
    assert (tmp_path / 'report.txt').read_text().startswith('Tracker on synthetic')
