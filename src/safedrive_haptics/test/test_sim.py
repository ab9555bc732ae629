# SPDX-License-Identifier: Apache-2.0
"""safedrive-haptics-sim --link: what it may replace, what it removes, a dangling link."""
import os
import subprocess

from safedrive_common.testing import python_module
from safedrive_haptics.emulator_process import EmulatorProcess


def run_sim(link):
    return subprocess.run(python_module('safedrive_haptics.sim', '--link', str(link)),
                          input='quit\n', capture_output=True, text=True, timeout=60)


def test_refuses_to_replace_a_file_that_is_not_its_own_link(tmp_path):
    regular = tmp_path / 'notes.txt'
    regular.write_text('keep me\n')
    elsewhere = tmp_path / 'other_link'
    elsewhere.symlink_to(regular)
    for path in (regular, elsewhere, tmp_path):
        result = run_sim(path)
        assert result.returncode == 2, result.stdout + result.stderr
        assert f'--link {path}' in result.stderr and 'refusing' in result.stderr
    assert regular.read_text() == 'keep me\n' and os.readlink(elsewhere) == str(regular)


def test_refuses_a_link_to_a_live_pty_and_replaces_a_dangling_one(tmp_path):
    link = tmp_path / 'haptics.pty'
    with EmulatorProcess(link) as first:
        result = run_sim(link)
        assert result.returncode == 2 and 'live pty' in result.stderr, result.stderr
        assert os.readlink(link) == first.path
    assert not os.path.lexists(link)                 # removed on a normal exit
    link.symlink_to('/dev/pts/99999')                # what a SIGKILLed emulator leaves
    with EmulatorProcess(link) as second:
        assert os.readlink(link) == second.path


def test_removes_only_its_own_link_on_exit(tmp_path):
    link = tmp_path / 'haptics.pty'
    with EmulatorProcess(link):
        os.unlink(link)
        link.write_text('somebody else\n')           # replaced while the emulator ran
    assert link.read_text() == 'somebody else\n'
