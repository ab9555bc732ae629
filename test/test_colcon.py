# SPDX-License-Identifier: Apache-2.0
"""colcon as a ROS user runs it: `colcon build --symlink-install`, `colcon test` and
`colcon test-result` in a fresh workspace outside this checkout.

The workspace holds copies (not links) of safedrive_common, _viz and _bringup, so the
packages' own conftest.py files must do the repository conftest's set-up, plus a throwaway
ament_python package with one passing and one failing test: colcon must run pytest (real
counts, not unittest's 0) and report the failure. The whole workspace: `make colcon-test`.
"""
import os
from pathlib import Path
import re
import shutil
import subprocess
import sys

import pytest

REPO = Path(__file__).resolve().parents[1]
VENV_BIN = Path(sys.executable).parent
BUILT = ('safedrive_common', 'safedrive_viz', 'safedrive_bringup')
TESTED = ('safedrive_common',)
THROWAWAY = 'safedrive_throwaway'
SUMMARY = re.compile(r'Summary: (\d+) tests?, (\d+) errors?, (\d+) failures?, (\d+) skipped')

pytestmark = pytest.mark.skipif(not (VENV_BIN / 'colcon').is_file(),
                                reason='colcon is not installed next to this interpreter')

PACKAGE_XML = f"""<?xml version="1.0"?>
<package format="3">
  <name>{THROWAWAY}</name>
  <version>0.0.0</version>
  <description>A package whose test fails (colcon must say so).</description>
  <maintainer email="safedrive@example.org">safedrive developers</maintainer>
  <license>Apache-2.0</license>
  <test_depend>python3-pytest</test_depend>
  <export><build_type>ament_python</build_type></export>
</package>
"""
SETUP_PY = f"""from setuptools import setup
setup(name='{THROWAWAY}', version='0.0.0', packages=['{THROWAWAY}'],
      data_files=[('share/ament_index/resource_index/packages', ['resource/{THROWAWAY}']),
                  ('share/{THROWAWAY}', ['package.xml'])],
      install_requires=['setuptools'], extras_require={{'test': ['pytest']}})
"""


def _env():
    env = dict(os.environ)
    env['PATH'] = f'{VENV_BIN}{os.pathsep}{env.get("PATH", "")}'
    env.pop('PYTEST_ADDOPTS', None)
    env.pop('AMENT_PREFIX_PATH', None)
    env['PYTHONWARNINGS'] = 'ignore'
    return env


def _colcon(workspace, *args, check=True):
    result = subprocess.run([str(VENV_BIN / 'colcon'), *args], cwd=workspace, env=_env(),
                            capture_output=True, text=True, timeout=300)
    if check:
        assert result.returncode == 0, \
            f'colcon {" ".join(args)}: exit {result.returncode}\n{result.stdout}\n{result.stderr}'
    return result


def _summary(result):
    found = SUMMARY.search(result.stdout)
    assert found, f'no summary in colcon test-result output:\n{result.stdout}'
    return dict(zip(('tests', 'errors', 'failures', 'skipped'), map(int, found.groups())))


def _throwaway(src):
    package = src / THROWAWAY
    (package / THROWAWAY).mkdir(parents=True)
    (package / THROWAWAY / '__init__.py').write_text('')
    (package / 'resource').mkdir()
    (package / 'resource' / THROWAWAY).write_text('')
    (package / 'test').mkdir()
    (package / 'test' / 'test_fails.py').write_text(
        'def test_passes():\n    assert True\n\n\ndef test_fails():\n    assert 1 == 2\n')
    (package / 'package.xml').write_text(PACKAGE_XML)
    (package / 'setup.py').write_text(SETUP_PY)
    (package / 'setup.cfg').write_text(
        f'[develop]\nscript_dir=$base/lib/{THROWAWAY}\n'
        f'[install]\ninstall_scripts=$base/lib/{THROWAWAY}\n')


@pytest.fixture(scope='module')
def workspace(tmp_path_factory, kitti_dir):
    workspace = tmp_path_factory.mktemp('colcon_ws')
    src = workspace / 'src'
    for package in BUILT:
        shutil.copytree(REPO / 'src' / package, src / package, ignore=shutil.ignore_patterns(
            'build', '*.egg-info', '__pycache__', '.pytest_cache'))
    _throwaway(src)
    os.environ['SAFEDRIVE_KITTI_DIR'] = str(kitti_dir)   # the copies are outside the checkout
    _colcon(workspace, 'build', '--symlink-install')
    return workspace


def test_build_installs_through_the_ament_index(workspace):
    install = workspace / 'install'
    for package in (*BUILT, THROWAWAY):
        assert (install / package / 'share' / 'ament_index' / 'resource_index' / 'packages'
                / package).is_file(), package
        assert (install / package / 'share' / package / 'package.xml').is_file(), package
    assert (install / 'safedrive_viz' / 'lib' / 'safedrive_viz' / 'safedrive-viz').is_file()
    for package in BUILT:       # what graph.yaml and the launch file look up in share/
        for folder in ('config', 'launch'):
            for path in sorted((REPO / 'src' / package / folder).glob('*')):
                assert (install / package / 'share' / package / folder / path.name).is_file(), \
                    f'{package}/{folder}/{path.name} is not installed (setup.py data_files)'


def test_colcon_test_runs_pytest_with_real_counts(workspace):
    _colcon(workspace, 'test', '--packages-select', *TESTED, '--return-code-on-test-failure',
            '--test-result-base', 'test_results_ok')
    result = _colcon(workspace, 'test-result', '--verbose', '--test-result-base',
                     'test_results_ok')
    summary = _summary(result)
    assert summary['tests'] >= 20, summary       # safedrive_common alone has 30
    assert summary['errors'] == summary['failures'] == 0, result.stdout


def test_a_failing_test_fails_colcon_test(workspace):
    run = _colcon(workspace, 'test', '--packages-select', THROWAWAY,
                  '--return-code-on-test-failure', '--test-result-base', 'test_results_bad',
                  check=False)
    assert run.returncode != 0, run.stdout
    result = _colcon(workspace, 'test-result', '--verbose', '--test-result-base',
                     'test_results_bad', check=False)
    assert result.returncode != 0
    assert _summary(result) == {'tests': 2, 'errors': 0, 'failures': 1, 'skipped': 0}
    assert 'test_fails' in result.stdout
