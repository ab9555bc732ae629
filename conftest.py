# SPDX-License-Identifier: Apache-2.0
"""Test-wide set-up: the middleware environment rules apply to every test process."""
import os
from pathlib import Path

import pytest

from safedrive_common.env import configure_process_environment, pick_domain_id

configure_process_environment()
os.environ.setdefault('ROS_DOMAIN_ID', str(pick_domain_id()))

REPO = Path(__file__).resolve().parent
KITTI = (REPO.parent / 'shared' / 'kitti').resolve()


@pytest.fixture(scope='session')
def kitti_dir():
    """../shared/kitti; tests that need real KITTI data fail loudly when it is missing."""
    if not KITTI.is_dir():
        pytest.fail(f'KITTI data not found at {KITTI} (expected ../shared/kitti beside the repo)')
    return KITTI
