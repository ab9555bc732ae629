# SPDX-License-Identifier: Apache-2.0
"""Level hysteresis and minimum on-time, and the frame result of the default profile."""
import math

import pytest

from safedrive_danger.common import TrackedObject
from safedrive_danger.config import DangerConfig
from safedrive_danger.core import DangerEvaluator
from safedrive_danger.history import ClosingAcceleration
from safedrive_danger.hysteresis import LevelHysteresis
from safedrive_danger.levels import haptic_level


@pytest.mark.parametrize('danger, level', [(0.0, 0), (6.99, 0), (7.0, 1), (7.99, 1),
                                           (8.0, 2), (9.0, 3), (9.99, 3), (10.0, 4)])
def test_table_3(danger, level):
    assert haptic_level(danger) == level


def test_rises_at_once_and_holds_for_min_on_time():
    hysteresis = LevelHysteresis(min_on_time_s=0.5, margin=0.5)
    assert hysteresis.update(0.0, 9.2) == 3
    assert hysteresis.update(0.1, 0.0) == 3       # held: on for only 0.1 s
    assert hysteresis.update(0.4, 0.0) == 3
    assert hysteresis.update(0.5, 0.0) == 0       # 0.5 s on: may drop
    assert hysteresis.update(0.6, 10.0) == 4


def test_margin_keeps_level_near_its_threshold():
    hysteresis = LevelHysteresis(min_on_time_s=0.0, margin=0.5)
    levels = [hysteresis.update(0.1 * i, d) for i, d in
              enumerate([7.1, 6.9, 7.05, 6.7, 6.4, 7.2])]
    assert levels == [1, 1, 1, 1, 0, 1]


def test_time_going_backwards_does_not_hold_forever():
    hysteresis = LevelHysteresis(min_on_time_s=0.5, margin=0.5)
    hysteresis.update(100.0, 9.5)
    assert hysteresis.update(1.0, 0.0) == 3
    assert hysteresis.update(1.5, 0.0) == 0


def estimator():
    return ClosingAcceleration(window_s=1.0, noise_floor_mps2=0.2, limit_mps2=10.0)


def test_closing_acceleration_and_its_sigma_from_both_ends_of_the_window():
    acc = estimator()
    for i in range(10):                   # steady for 0.9 s
        result = acc.update(0.1 * i, {1: (5.0, 0.3)})[1]
        if i < 8:                         # less than 0.8 window: no estimate yet
            assert result == (0.0, math.inf)
    for k in range(1, 11):                # then the gap closes faster by 3 m/s^2
        a, sigma = acc.update(0.9 + 0.1 * k, {1: (5.0 + 0.3 * k, 0.4)})[1]
    assert a == pytest.approx(3.0)
    assert sigma == pytest.approx(math.hypot(0.4, 0.3) / 1.0)


def test_closing_acceleration_sigma_floor_limit_and_forgetting():
    acc = estimator()
    for i in range(11):
        a, sigma = acc.update(0.1 * i, {1: (30.0 * i, 0.0)})[1]
    assert a == 10.0 and sigma == 0.2               # clamped; floor
    assert acc.update(1.1, {2: (1.0, 0.1)}) == {2: (0.0, math.inf)}    # track 1 gone
    assert acc.update(1.2, {2: None}) == {2: (0.0, math.inf)}
    assert acc._tracks == {}


def test_default_frame_holds_level_while_danger_flickers():
    evaluator = DangerEvaluator(DangerConfig().validate())
    near = TrackedObject(3, 'Car', 10.0, 0.0, velocity_longitudinal_mps=-4.0)   # TTC 2.5 s
    levels = []
    for i in range(6):
        objects = [near] if i % 2 == 0 else []
        levels.append(evaluator.evaluate(0.1 * i, 4.0, objects).haptic_level)
    assert levels == [1, 1, 1, 1, 1, 1]
    frame = evaluator.evaluate(0.6, 4.0, [near])
    assert frame.max_danger_track_id == 3 and frame.raw_level == 1


def test_a_near_object_alone_cannot_hold_a_warning_forever():
    # Found on KITTI 0052: a car 4.5 m ahead sits at the proximity cap; with the cap at
    # 6.5 and a 0.5 margin, level 1 never dropped. The config now forbids that.
    config = DangerConfig().validate()
    evaluator = DangerEvaluator(config)
    near = TrackedObject(1, 'Car', 4.5, 0.0)                     # not closing
    # Closing at 3 m/s (ego 3 m/s): braking after 1 s needs 3 m/s^2, a real warning.
    closing = TrackedObject(1, 'Car', 4.5, 0.0, velocity_longitudinal_mps=-3.0)
    assert evaluator.evaluate(0.0, 3.0, [closing]).haptic_level >= 1
    levels = [evaluator.evaluate(0.1 * i, 3.0, [near]).haptic_level for i in range(1, 12)]
    assert levels[-1] == 0
    with pytest.raises(ValueError, match='proximity_max_danger'):
        DangerConfig(proximity_max_danger=6.6).validate()
