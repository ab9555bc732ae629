# SPDX-License-Identifier: Apache-2.0
"""Table 3, minimum on-time, watchdog and brake request, on the pure controller."""
import math

import pytest

from safedrive_haptics.controller import DangerFrame, HapticController
from safedrive_haptics.levels import level_for_danger, MinimumOnTime


@pytest.mark.parametrize('danger, level', [
    (0.0, 0), (6.99, 0), (7.0, 1), (7.99, 1), (8.0, 2), (8.99, 2), (9.0, 3), (9.99, 3),
    (10.0, 3), (12.0, 3)])
def test_table_3(danger, level):
    assert level_for_danger(danger) == level


def test_table_3_refuses_nan():
    with pytest.raises(ValueError):
        level_for_danger(math.nan)


def test_minimum_on_time_delays_only_the_end_of_a_warning():
    hold = MinimumOnTime([0.5, 0.375, 0.25])      # times exact in binary floating point
    assert hold.update(2, now=0.0) == 2
    assert hold.update(0, now=0.25) == 2          # level 2 must last 0.375 s
    assert hold.update(3, now=0.25) == 3          # a higher level takes over at once
    assert hold.update(1, now=0.375) == 3
    assert hold.update(1, now=0.5) == 1           # level 3 lasted its 0.25 s
    assert hold.update(0, now=0.75) == 1
    assert hold.update(0, now=1.0) == 0


def test_minimum_on_time_counts_from_the_last_request():
    hold = MinimumOnTime([0.5, 0.375, 0.25])
    assert hold.update(2, now=0.0) == 2
    assert hold.update(2, now=0.25) == 2
    assert hold.update(0, now=0.5) == 2           # 0.25 s after the last request
    assert hold.update(0, now=0.625) == 0


def test_minimum_on_time_rejects_wrong_parameters():
    with pytest.raises(ValueError):
        MinimumOnTime([0.5, 0.5])
    with pytest.raises(ValueError):
        MinimumOnTime([0.5, -1.0, 0.5])


def good(danger, track=1, node_level=0, header='h'):
    return DangerFrame(valid=True, max_danger=danger, track_id=track, haptic_level=node_level,
                       header=header)


def controller(now=0.0):
    return HapticController(0.3, [0.0, 0.0, 0.0], now)


def test_level_is_the_higher_of_table_3_and_the_danger_node():
    c = controller()
    assert c.on_danger(good(7.5, node_level=0), 0.0).pattern == '1'
    assert c.on_danger(good(7.5, node_level=2), 0.01).pattern == '2'    # node's hysteresis
    assert c.on_danger(good(9.5, node_level=1), 0.02).pattern == '3'
    assert c.on_danger(good(5.0, node_level=4), 0.03).pattern == '3'    # LEVEL_EBA vibrates 3
    decision = c.on_danger(good(5.0, node_level=9), 0.04)
    assert decision.pattern == '0' and decision.notes


def test_brake_request_only_from_danger_of_ten():
    c = controller()
    assert c.on_danger(good(9.99, node_level=4), 0.0).eba is None
    request = c.on_danger(good(10.0, track=7, header='frame 2'), 0.01).eba
    assert (request.active, request.track_id, request.danger, request.header) == \
        (True, 7, 10.0, 'frame 2')
    assert c.on_danger(good(10.5, track=7), 0.02).eba is None          # only on change
    assert c.on_danger(good(11.0, track=8), 0.03).eba.track_id == 8    # new target
    withdrawn = c.on_danger(good(4.0, track=8, header='frame 5'), 0.04).eba
    assert (withdrawn.active, withdrawn.track_id, withdrawn.header) == (False, 8, 'frame 5')


def test_watchdog_stale_faults_once_and_recovers():
    c = controller()
    c.on_danger(good(8.0), 0.0)
    assert c.tick(0.3).pattern == '2'                                   # 0.3 s is not stale
    first = c.tick(0.31)
    assert first.pattern == 'F' and 'stale' in first.fault_started
    later = c.tick(0.5)
    assert later.pattern == 'F' and later.fault_started is None         # said only once
    back = c.on_danger(good(8.0), 0.6)
    assert back.pattern == '2' and back.fault_cleared


def test_fault_pattern_from_the_start_until_the_first_valid_frame():
    c = controller(now=100.0)
    assert c.pattern == 'F'
    first = c.tick(100.0)
    assert first.pattern == 'F' and 'no danger frame yet' in first.fault_started
    for step in range(1, 30):                   # never 0 before a frame said "no danger"
        later = c.tick(100.0 + 0.02 * step)
        assert later.pattern == 'F' and later.fault_started is None
    assert c.on_danger(DangerFrame(valid=False, max_danger=0.0), 100.7).pattern == 'F'
    back = c.on_danger(good(0.0), 100.8)
    assert back.pattern == '0' and back.fault_cleared


def test_negative_danger_is_invalid():
    c = controller()
    decision = c.on_danger(good(-1.0), 0.0)
    assert decision.pattern == 'F' and '< 0' in decision.fault_started


def test_invalid_frames_fault_once_and_withdraw_the_brake():
    c = controller()
    c.on_danger(good(10.0, track=3), 0.0)
    bad = DangerFrame(valid=False, max_danger=0.0, invalid_reason='tracks stale')
    first = c.on_danger(bad, 0.05)
    assert first.pattern == 'F' and 'tracks stale' in first.fault_started
    assert first.eba.active is False and first.eba.track_id == 3
    for step in range(1, 5):
        repeat = c.on_danger(bad, 0.05 + 0.05 * step)
        assert repeat.pattern == 'F' and repeat.fault_started is None and repeat.eba is None
    assert c.tick(0.3).pattern == 'F'                                   # ticks keep the fault
    assert c.on_danger(good(0.0), 0.35).fault_cleared


def test_non_finite_danger_is_a_fault_not_a_crash():
    c = controller()
    decision = c.on_danger(good(math.nan), 0.0)
    assert decision.pattern == 'F' and 'nan' in decision.fault_started


def test_fault_resets_the_minimum_on_time():
    c = HapticController(0.3, [1.0, 1.0, 1.0], 0.0)
    c.on_danger(good(9.5), 0.0)
    c.on_danger(DangerFrame(valid=False, max_danger=0.0), 0.1)
    assert c.on_danger(good(7.2), 0.2).pattern == '1'                  # not held at 3
