# SPDX-License-Identifier: Apache-2.0
"""Files, executables and caches are found as a colcon install lays them out."""
import os

import pytest
from safedrive_common import paths


@pytest.fixture
def colcon_prefix(tmp_path, monkeypatch):
    """A colcon-style install prefix holding package `demo_pkg` (ament index, share, lib)."""
    prefix = tmp_path / 'install' / 'demo_pkg'
    (prefix / paths.PACKAGE_INDEX).mkdir(parents=True)
    (prefix / paths.PACKAGE_INDEX / 'demo_pkg').write_text('')
    (prefix / 'share' / 'demo_pkg' / 'config').mkdir(parents=True)
    (prefix / 'share' / 'demo_pkg' / 'package.xml').write_text('<package/>')
    script = prefix / 'lib' / 'demo_pkg' / 'demo-tool'
    script.parent.mkdir(parents=True)
    script.write_text('#!/bin/sh\n')
    script.chmod(0o755)
    monkeypatch.setenv('AMENT_PREFIX_PATH', f'{tmp_path / "elsewhere"}{os.pathsep}{prefix}')
    return prefix


def test_share_and_executables_through_the_ament_index(colcon_prefix):
    assert paths.package_prefix('demo_pkg') == colcon_prefix
    assert paths.package_share('demo_pkg') == colcon_prefix / 'share' / 'demo_pkg'
    assert paths.find_executable('demo-tool') == colcon_prefix / 'lib' / 'demo_pkg' / 'demo-tool'
    assert paths.find_executable('no-such-tool') is None


def test_unknown_package_names_every_place_looked(colcon_prefix):
    with pytest.raises(FileNotFoundError, match='no_such_pkg.*AMENT_PREFIX_PATH'):
        paths.package_share('no_such_pkg')


def test_source_packages_still_resolve_without_an_index(monkeypatch):
    monkeypatch.delenv('AMENT_PREFIX_PATH', raising=False)
    assert (paths.package_share('safedrive_common') / 'package.xml').is_file()


def test_cache_is_configurable_and_xdg_outside_a_checkout(tmp_path, monkeypatch):
    monkeypatch.setenv('SAFEDRIVE_CACHE_DIR', str(tmp_path / 'configured'))
    assert paths.cache_dir('models') == tmp_path / 'configured' / 'models'
    assert (tmp_path / 'configured' / 'models').is_dir()
    monkeypatch.delenv('SAFEDRIVE_CACHE_DIR')
    monkeypatch.setenv('XDG_CACHE_HOME', str(tmp_path / 'xdg'))
    monkeypatch.setattr(paths, 'repo_root', lambda: None)
    assert paths.cache_dir('models') == tmp_path / 'xdg' / 'safedrive' / 'models'


def test_kitti_root_from_the_environment(tmp_path, monkeypatch):
    monkeypatch.setenv('SAFEDRIVE_KITTI_DIR', str(tmp_path))
    assert paths.kitti_root() == tmp_path.resolve()
    monkeypatch.setenv('SAFEDRIVE_KITTI_DIR', str(tmp_path / 'missing'))
    with pytest.raises(FileNotFoundError, match='SAFEDRIVE_KITTI_DIR'):
        paths.kitti_root()
