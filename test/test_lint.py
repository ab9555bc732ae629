# SPDX-License-Identifier: Apache-2.0
"""ament_flake8 (PEP 8, 99 columns, import order, quotes) over all project Python code."""
from pathlib import Path
import re
import subprocess
import sys

REPO = Path(__file__).resolve().parents[1]


def test_ament_flake8_clean():
    paths = [str(p) for p in [REPO / 'src', REPO / 'test', REPO / 'tools', REPO / 'conftest.py']
             if p.exists()]
    # --exclude takes the rest of the command line (nargs='*'): it must come last.
    result = subprocess.run(
        [str(Path(sys.executable).parent / 'ament_flake8'), *paths,
         '--exclude', 'build', '.venv', '*.egg-info', '__pycache__'],
        capture_output=True, text=True)
    assert result.returncode == 0, result.stdout[-6000:] + result.stderr[-2000:]
    checked = int(re.search(r'(\d+) files checked', result.stdout).group(1))
    assert checked >= 100, f'only {checked} files checked: paths lost?'
