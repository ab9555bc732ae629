# SPDX-License-Identifier: Apache-2.0
"""The paper profile against the worked values of issue 6 and its three known defects."""
import math

import pytest

from safedrive_danger.common import remap, TrackedObject
from safedrive_danger.config import DangerConfig
from safedrive_danger.core import DangerEvaluator
from safedrive_danger.levels import (CRITERION_DISTANCE, CRITERION_INTERSECTION,
                                     CRITERION_STOPPING_DISTANCE, LEVEL_EBA, ZONE_ATTENTION,
                                     ZONE_DANGER, ZONE_IGNORED, ZONE_SAFE)
from safedrive_danger.paper import evaluate_object, stopping_distance_m

PAPER = DangerConfig(profile='paper').validate()


def danger(obj, speed=10.0):
    return evaluate_object(obj, speed, PAPER)


def test_remap_clamps_and_maps_linearly():
    assert remap(0.0, -10.0, 10.0, 0.0, 10.0) == pytest.approx(5.0)
    assert remap(-30.0, -10.0, 10.0, 0.0, 10.0) == 0.0
    assert remap(30.0, -10.0, 10.0, 0.0, 10.0) == 10.0
    assert remap(25.0, 0.0, 50.0, 10.0, 0.0) == pytest.approx(5.0)


def test_stopping_distance_at_10_mps():
    assert stopping_distance_m(10.0, PAPER) == pytest.approx(16.371, abs=5e-4)
    assert stopping_distance_m(0.0, PAPER) == 0.0


def test_car_10_m_ahead_in_danger_zone_scores_8_2():
    result = danger(TrackedObject(1, 'Car', 10.0, 0.0))
    assert result.zone == ZONE_DANGER
    assert result.criterion == CRITERION_STOPPING_DISTANCE
    assert round(result.danger, 1) == 8.2
    assert result.haptic_level == 2


def test_pedestrian_10_m_ahead_is_capped_at_10():
    result = danger(TrackedObject(1, 'Pedestrian', 10.0, 0.0))
    assert result.danger == 10.0
    assert result.haptic_level == LEVEL_EBA


def test_car_at_20_3_not_crossing_scores_4_8():
    result = danger(TrackedObject(1, 'Car', 20.0, 3.0))
    assert result.zone == ZONE_ATTENTION and result.criterion == CRITERION_DISTANCE
    assert round(result.danger, 1) == 4.8


def test_car_at_20_7_scores_3_2():
    result = danger(TrackedObject(1, 'Car', 20.0, 7.0))
    assert result.zone == ZONE_SAFE
    assert round(result.danger, 1) == 3.2


@pytest.mark.parametrize('lateral, zone', [(1.99, ZONE_DANGER), (-2.0, ZONE_DANGER),
                                           (2.01, ZONE_ATTENTION), (-5.0, ZONE_ATTENTION),
                                           (5.01, ZONE_SAFE), (-10.0, ZONE_SAFE),
                                           (10.01, ZONE_IGNORED), (-12.0, ZONE_IGNORED)])
def test_zones_by_absolute_lateral_distance(lateral, zone):
    assert danger(TrackedObject(1, 'Car', 20.0, lateral)).zone == zone


def test_ignored_objects_score_zero():
    assert danger(TrackedObject(1, 'Car', 5.0, 11.0)).danger == 0.0
    assert danger(TrackedObject(1, 'Car', 50.1, 0.0), speed=30.0).zone == ZONE_IGNORED
    assert danger(TrackedObject(1, 'Car', 50.0, 0.0), speed=30.0).danger > 0.0
    assert danger(TrackedObject(1, 'Car', 5.0, 0.0, range_trusted=False)).danger == 0.0
    assert danger(TrackedObject(1, 'Car', math.nan, 0.0)).zone == ZONE_IGNORED


def crossing(lateral, lateral_speed):
    # Ego at 10 m/s arrives at x = 20 m after 2 s; the walker reaches lateral 0 after
    # |lateral| / |speed| s.
    return TrackedObject(1, 'Car', 20.0, lateral, velocity_lateral_mps=lateral_speed)


def test_intersection_criterion_raises_danger_on_both_sides():
    still = danger(crossing(3.0, 0.0)).danger
    left = danger(crossing(3.0, -1.5))      # t_c = 2.0 s = arrival: e * 0 -> D = 8 * 0.8
    right = danger(crossing(-3.0, 1.5))     # the authors' code had t_c < 0 here
    assert left.criterion == CRITERION_INTERSECTION == right.criterion
    assert left.danger == pytest.approx(right.danger)
    assert left.danger == pytest.approx(8.0)
    assert left.danger > still


def test_intersection_needs_motion_towards_path_and_matching_times():
    assert danger(crossing(3.0, 1.5)).criterion == CRITERION_DISTANCE      # moving away
    assert danger(crossing(-3.0, -1.5)).criterion == CRITERION_DISTANCE    # moving away
    assert danger(crossing(3.0, -0.9)).criterion == CRITERION_DISTANCE     # t_c 3.3 s
    assert danger(crossing(3.0, -3.0)).criterion == CRITERION_DISTANCE     # |1 - 2| = 1 s
    partial = danger(crossing(3.0, -2.0))                                  # |1.5 - 2| = 0.5
    assert partial.criterion == CRITERION_INTERSECTION
    expected = (10.0 - remap(math.hypot(20.0, 3.0) * 0.5, 0.0, 50.0, 0.0, 10.0)) * 0.8
    assert partial.danger == pytest.approx(round(expected, 1))


def test_standing_ego_car_never_divides_by_zero():
    result = danger(crossing(3.0, -1.5), speed=0.0)
    assert result.criterion == CRITERION_DISTANCE
    assert math.isfinite(result.danger)
    assert danger(TrackedObject(1, 'Car', 5.0, 0.0), speed=0.0).danger == pytest.approx(
        round(remap(-5.0, -10.0, 10.0, 0.0, 10.0), 1))


def test_frame_result_and_no_hysteresis_in_paper_profile():
    evaluator = DangerEvaluator(PAPER)
    objects = [TrackedObject(7, 'Car', 20.0, 7.0), TrackedObject(9, 'Car', 10.0, 0.0)]
    frame = evaluator.evaluate(0.0, 10.0, objects)
    assert frame.max_danger == pytest.approx(frame.objects[1].danger)
    assert frame.max_danger_track_id == 9
    assert frame.haptic_level == 2
    later = evaluator.evaluate(0.1, 10.0, [TrackedObject(7, 'Car', 20.0, 7.0)])
    assert later.haptic_level == 0          # paper: the level follows D frame by frame
    empty = evaluator.evaluate(0.2, 10.0, [])
    assert (empty.max_danger, empty.max_danger_track_id, empty.haptic_level) == (0.0, 0, 0)


def test_negative_ego_speed_counts_as_standing_still():
    evaluator = DangerEvaluator(PAPER)
    car = [TrackedObject(1, 'Car', 5.0, 0.0)]
    assert evaluator.evaluate(0.0, -0.17, car).max_danger == pytest.approx(
        evaluator.evaluate(0.1, 0.0, car).max_danger)


def paper_equations(x, y, vy, v, cls):
    """Our own transcription of the paper's equations (D, level), the 3 defects fixed.

    Written from the paper, not from paper.py: zones abs(y) <= 2 / 5 / 10 m, objects
    beyond 50 m ignored, s = v t_r + v^2 / (2 mu g), D rounded to 0.1, Table 3 levels.
    """
    vul = {'Car': 1.0, 'Pedestrian': 1.5, 'Cyclist': 1.5, 'Truck': 0.8}[cls]

    def rm(value, a, b, c, d):
        value = min(max(value, a), b)
        return c + (value - a) * (d - c) / (b - a)

    if x > 50.0 or abs(y) > 10.0:
        d = 0.0
    elif abs(y) <= 2.0:
        s = v * 1.0 + v * v / (2.0 * 0.8 * 9.81)
        d = rm(s - x, -10.0, 10.0, 0.0, 10.0) * vul
    else:
        e = math.hypot(x, y)
        if abs(y) <= 5.0:
            towards = -vy if y > 0 else vy                  # fixed sign (defect 1)
            t_c = abs(y) / towards if towards > 0 else math.inf
            t_x = x / v if v > 0 else math.inf              # no x / 0 (defect 2)
            if t_c < 3.0 and abs(t_c - t_x) < 1.0:
                e *= abs(t_c - t_x)
            d = (10.0 - rm(e, 0.0, 50.0, 0.0, 10.0)) * vul * 0.8
        else:
            d = (10.0 - rm(e, 5.0, 50.0, 0.0, 10.0)) * vul * 0.5
    d = round(min(max(d, 0.0), 10.0), 1)
    level = 4 if d >= 10 else 3 if d >= 9 else 2 if d >= 8 else 1 if d >= 7 else 0
    return d, level


def test_paper_profile_matches_the_equations_on_random_cases():
    import numpy as np
    rng = np.random.default_rng(14)
    mismatches, levels_seen = [], set()
    for _ in range(4000):
        x = float(rng.uniform(0.0, 60.0))
        y = float(rng.choice([rng.uniform(-11.0, 11.0),               # anywhere
                              rng.choice([-10.0, -5.0, -2.0, 2.0, 5.0, 10.0])]))  # edges
        vy = float(rng.uniform(-3.0, 3.0))
        v = float(rng.choice([0.0, rng.uniform(0.0, 30.0)]))
        cls = str(rng.choice(['Car', 'Pedestrian', 'Cyclist', 'Truck']))
        result = danger(TrackedObject(1, cls, x, y, velocity_lateral_mps=vy), speed=v)
        expected = paper_equations(x, y, vy, v, cls)
        levels_seen.add(expected[1])
        if (result.danger, result.haptic_level) != pytest.approx(expected):
            mismatches.append((x, y, vy, v, cls, result.danger, expected))
    assert not mismatches, mismatches[:5]
    assert levels_seen == {0, 1, 2, 3, 4}          # every level was exercised
