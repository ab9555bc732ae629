# SPDX-License-Identifier: Apache-2.0
"""Demo report: EBA counted as episodes of a republished state, not as messages."""
from types import SimpleNamespace

from safedrive_bringup.report import eba_episodes


def _states(*active):
    return [(i, SimpleNamespace(active=a)) for i, a in enumerate(active)]


def test_a_republished_request_is_one_episode():
    assert eba_episodes(_states(False, True, True, True, False, False)) == 1


def test_each_rise_is_an_episode_and_no_request_is_zero():
    assert eba_episodes(_states(True, False, True, True, False, True)) == 3
    assert eba_episodes(_states(False, False)) == 0
    assert eba_episodes([]) == 0
