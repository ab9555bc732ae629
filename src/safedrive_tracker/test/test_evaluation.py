# SPDX-License-Identifier: Apache-2.0
"""The scoring itself, and the comparison of both methods on the tracker scenarios."""
import numpy as np
import pytest

from safedrive_common.scenarios import TRACKER_SCENARIOS
from safedrive_tracker.core import STATE_CONFIRMED, TrackEstimate
from safedrive_tracker.evaluation import compare, score

SEEDS = range(20)


def estimate_of(truth, track_id, age=5, dx=0.0):
    return TrackEstimate(
        id=track_id, class_name=truth.class_name, state=STATE_CONFIRMED,
        longitudinal_m=truth.longitudinal_m + dx, lateral_m=truth.lateral_m,
        velocity_longitudinal_mps=truth.velocity_longitudinal_mps + 1.0,
        velocity_lateral_mps=truth.velocity_lateral_mps, position_std_m=0.1,
        velocity_longitudinal_std_mps=0.1, velocity_lateral_std_mps=0.1,
        absolute_velocity_valid=False, absolute_velocity_longitudinal_mps=0.0,
        absolute_velocity_lateral_mps=0.0, age_frames=age, missed_frames=0,
        last_measurement=None)


def test_truth_as_tracks_scores_perfectly():
    scenario = TRACKER_SCENARIOS['pedestrians_crossing']()
    per_frame = [[estimate_of(o, 100 + o.track_id) for o in f.objects] for f in scenario.frames]
    result = score(scenario, per_frame)
    assert result.mota == 1.0 and result.id_switches == 0 and result.fragmentations == 0
    assert result.track_ids == result.objects == 2
    assert result.velocity_rmse_mps() == pytest.approx((1.0, 0.0))


def test_swapped_ids_count_as_switches_and_lost_tracks_as_fragments():
    scenario = TRACKER_SCENARIOS['pedestrians_crossing']()
    per_frame = []
    for index, frame in enumerate(scenario.frames):
        swap = index >= 30
        tracks = [estimate_of(o, 100 + (3 - o.track_id if swap else o.track_id))
                  for o in frame.objects]
        per_frame.append([] if index in (10, 11) else tracks)
    result = score(scenario, per_frame)
    assert result.id_switches == 2
    assert result.fragmentations == 2
    assert result.misses == 4
    assert result.false_positives == 0


def test_far_off_tracks_are_false_positives_and_misses():
    scenario = TRACKER_SCENARIOS['lead_car_braking']()
    per_frame = [[estimate_of(o, 1, dx=10.0) for o in f.objects] for f in scenario.frames]
    result = score(scenario, per_frame)
    assert result.true_positives == 0
    assert result.misses == result.false_positives == len(scenario.frames)


@pytest.fixture(scope='module')
def comparison():
    return compare(TRACKER_SCENARIOS, seeds=SEEDS)


@pytest.mark.parametrize('name', ['pedestrians_crossing', 'occluded_car'])
def test_default_method_keeps_ids_through_crossing_and_occlusion(comparison, name):
    kalman = comparison[name, 'kalman']
    assert kalman.id_switches == 0
    assert kalman.fragmentations == 0
    assert kalman.track_ids == kalman.objects     # one id per object and run


def test_paper_method_loses_the_occluded_car(comparison):
    euclidean = comparison['occluded_car', 'euclidean']
    assert euclidean.id_switches >= len(SEEDS)


@pytest.mark.parametrize('name', sorted(TRACKER_SCENARIOS))
def test_default_velocity_error_clearly_below_the_papers(comparison, name):
    kalman = np.array(comparison[name, 'kalman'].velocity_rmse_mps())
    euclidean = np.array(comparison[name, 'euclidean'].velocity_rmse_mps())
    assert np.all(kalman < 0.5 * euclidean), (kalman, euclidean)


@pytest.mark.parametrize('name', sorted(TRACKER_SCENARIOS))
def test_default_method_tracks_most_of_the_truth(comparison, name):
    assert comparison[name, 'kalman'].mota > 0.9


def test_out_of_view_truth_is_not_missed():
    scenario = TRACKER_SCENARIOS['lead_car_braking']()
    nothing = [[] for _ in scenario.frames]
    assert score(scenario, nothing).misses == len(scenario.frames)
    assert score(scenario, nothing, in_view=lambda truth: False).misses == 0
