# SPDX-License-Identifier: Apache-2.0
"""The repository conftest's set-up here too, so `colcon test` can run this package alone."""
import pytest
from safedrive_common import testing

testing.prepare_test_session()
kitti_dir = pytest.fixture(scope='session', name='kitti_dir')(testing.kitti_dir)
