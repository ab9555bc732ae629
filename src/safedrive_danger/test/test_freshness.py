# SPDX-License-Identifier: Apache-2.0
"""Which ego speed a frame gets, on the data clock."""
import math

import pytest

from safedrive_danger.freshness import EgoSpeedBuffer

T = 1317042000.0     # 2011: the node clock is years away, and must not matter


def test_closest_stamp_wins_and_age_is_data_time():
    buffer = EgoSpeedBuffer(max_age_s=0.5)
    for i in range(5):
        assert buffer.add(T + 0.1 * i, 10.0 + i) == ''
    assert buffer.speed_for(T + 0.21).speed_mps == 12.0     # nearest: T + 0.2
    assert buffer.speed_for(T + 0.85).valid                 # 0.45 s after the newest
    late = buffer.speed_for(T + 1.0)
    assert not late.valid and 'older than the tracks' in late.reason
    early = buffer.speed_for(T - 0.8)
    assert not early.valid and 'newer than the tracks' in early.reason


def test_nothing_received_and_fallback():
    assert 'no ego speed' in EgoSpeedBuffer(0.5).speed_for(T).reason
    fallback = EgoSpeedBuffer(0.5, fallback_speed_mps=8.0)
    assert fallback.speed_for(T).speed_mps == 8.0
    fallback.add(T, 3.0)
    assert fallback.speed_for(T + 5.0).speed_mps == 8.0     # stale -> the fallback


def test_unusable_speeds_are_refused():
    buffer = EgoSpeedBuffer(0.5)
    assert buffer.add(T, math.nan)
    assert buffer.add(T, math.inf)
    assert 'no header stamp' in buffer.add(0.0, 5.0)
    assert not buffer.speed_for(T).valid
    assert buffer.add(T, -0.17) == ''          # odometry noise at a standstill: kept
    assert buffer.speed_for(T).speed_mps == -0.17


def test_bag_loop_drops_the_old_speeds():
    buffer = EgoSpeedBuffer(0.5)
    buffer.add(T + 30.0, 9.0)
    buffer.add(T, 4.0)            # replay started over
    assert buffer.speed_for(T).speed_mps == 4.0
    assert not buffer.speed_for(T + 30.0).valid


def test_speeds_are_kept_for_the_pipeline_delay():
    buffer = EgoSpeedBuffer(0.5, history_s=5.0)
    for i in range(100):                      # 100 Hz CAN speed for 1 s
        buffer.add(T + 0.01 * i, 10.0 + 0.01 * i)
    assert buffer.speed_for(T + 0.5).speed_mps == pytest.approx(10.5)
    buffer.add(T + 10.0, 3.0)                 # 9 s later: the old ones are dropped
    assert not buffer.speed_for(T + 0.5).valid
