# SPDX-License-Identifier: Apache-2.0
"""The default tracker (constant-velocity Kalman filter, Hungarian assignment)."""
import numpy as np
import pytest

from safedrive_common.scenarios import (
    Measurement, STATUS_ABOVE_HORIZON, STATUS_BEYOND_MAX_RANGE, STATUS_CUT_OFF_BOTTOM,
    STATUS_INVALID_BOX)
from safedrive_tracker.core import (
    make_tracker, STATE_COASTING, STATE_CONFIRMED, STATE_TENTATIVE, TrackerConfig)
from safedrive_tracker.kalman import KalmanTracker


def car(x, y=0.0, cls='Car', status=0):
    return Measurement(cls, x, y, status)


def test_make_tracker_defaults_to_kalman():
    assert isinstance(make_tracker(), KalmanTracker)
    assert TrackerConfig().method == 'kalman'


def test_states_go_tentative_confirmed_coasting_deleted():
    tracker = make_tracker(TrackerConfig(max_coast_s=0.35))
    states = []
    for frame in range(2):
        (track,) = tracker.update(0.1 * frame, [car(20.0)])
        states.append(track.state)
    assert states == [STATE_TENTATIVE, STATE_CONFIRMED]   # two stamps 0.1 s apart
    for frame in range(2, 5):
        (track,) = tracker.update(0.1 * frame, [])
        assert track.state == STATE_COASTING
        assert track.missed_frames == frame - 1
    assert tracker.update(0.5, []) == []          # 0.4 s unseen > 0.35 s: deleted
    assert track.age_frames == 4


def test_confirmation_counts_stamps_not_calls():
    # The same frame delivered three times: one observation, no confirmation, no
    # second track, no coasting. The old tracker confirmed on the third call.
    tracker = make_tracker()
    for _ in range(3):
        (track,) = tracker.update(5.0, [car(20.0)])
        assert track.state == STATE_TENTATIVE and track.missed_frames == 0
    # 20 ms later (a second camera, a split message): still too soon to confirm.
    (track,) = tracker.update(5.02, [car(20.0)])
    assert track.state == STATE_TENTATIVE
    (track,) = tracker.update(5.1, [car(20.0)])
    assert track.state == STATE_CONFIRMED


def test_coasting_is_counted_by_time():
    # A 30 Hz stream: 8 frames without detections are 0.27 s, well inside max_coast_s;
    # the old tracker deleted after 8 calls whatever their spacing.
    tracker = make_tracker()
    for frame in range(5):
        tracker.update(frame / 30.0, [car(20.0)])
    for frame in range(5, 14):
        (track,) = tracker.update(frame / 30.0, [])
    assert track.state == STATE_COASTING and track.missed_frames == 9


def test_tentative_track_dies_quickly():
    tracker = make_tracker()
    tracker.update(0.0, [car(20.0)])
    assert len(tracker.update(0.1, [])) == 1
    assert tracker.update(0.2, []) == []


def test_velocity_converges_and_uncertainty_shrinks():
    rng = np.random.default_rng(0)
    tracker = make_tracker()
    stds = []
    for frame in range(40):
        t = 0.1 * frame
        x = 30.0 - 5.0 * t          # noise as the ranging model says: 0.001 d^2
        (track,) = tracker.update(t, [car(x + rng.normal(0, 0.001 * x * x),
                                          1.0 + 0.5 * t + rng.normal(0, 0.15))])
        stds.append(track.velocity_longitudinal_std_mps)
    # Within 3 sigma of the truth by the filter's own uncertainty, which has shrunk.
    assert abs(track.velocity_longitudinal_mps + 5.0) < 3.0 * track.velocity_longitudinal_std_mps
    assert abs(track.velocity_lateral_mps - 0.5) < 3.0 * track.velocity_lateral_std_mps
    assert stds[-1] < stds[2] / 3
    assert track.longitudinal_m == pytest.approx(30.0 - 5.0 * 3.9, abs=0.6)


def test_time_steps_come_from_the_stamps():
    # 5 Hz stamps: a tracker assuming 0.1 s would report half the speed.
    tracker = make_tracker()
    for frame in range(30):
        t = 0.2 * frame
        (track,) = tracker.update(100.0 + t, [car(40.0 - 4.0 * t)])
    assert track.velocity_longitudinal_mps == pytest.approx(-4.0, abs=0.05)


def test_stamp_going_back_resets_without_huge_velocities():
    messages = []
    tracker = make_tracker(log=messages.append)
    for frame in range(10):
        (first,) = tracker.update(50.0 + 0.1 * frame, [car(20.0 - 0.3 * frame)])
    (after,) = tracker.update(50.0, [car(20.0)])      # the bag loops
    assert tracker.resets == 1 and 'went back' in messages[0]
    assert after.id != first.id                       # ids are never reused
    assert after.state == STATE_TENTATIVE and after.velocity_longitudinal_mps == 0.0


def test_long_gap_resets():
    messages = []
    tracker = make_tracker(TrackerConfig(max_time_gap_s=1.0), log=messages.append)
    tracker.update(0.0, [car(20.0)])
    tracker.update(5.0, [car(20.0)])
    assert tracker.resets == 1 and 'jumped forward' in messages[0]


def test_classes_never_mix():
    tracker = make_tracker()
    for frame in range(3):
        tracker.update(0.1 * frame, [car(15.0)])
    tracks = tracker.update(0.3, [car(15.0, cls='Pedestrian')])
    assert sorted(t.class_name for t in tracks) == ['Car', 'Pedestrian']
    assert len({t.id for t in tracks}) == 2


def test_two_objects_assigned_globally():
    # Detections given in either order end up on the same tracks.
    tracker = make_tracker()
    for frame in range(5):
        t = 0.1 * frame
        detections = [car(20.0, 1.0), car(21.0, -1.0)]
        tracks = tracker.update(t, detections[::-1] if frame % 2 else detections)
    by_id = {t.id: t.lateral_m for t in tracks}
    assert len(by_id) == 2
    assert sorted(by_id.values()) == pytest.approx([-1.0, 1.0], abs=0.05)


@pytest.mark.parametrize('status', [STATUS_ABOVE_HORIZON, STATUS_INVALID_BOX,
                                    STATUS_BEYOND_MAX_RANGE])
def test_unusable_statuses_are_ignored(status):
    tracker = make_tracker()
    assert tracker.update(0.0, [car(20.0, status=status)]) == []
    assert tracker.update(0.1, [car(float('nan'))]) == []


def test_cut_off_range_is_an_upper_bound():
    tracker = make_tracker()
    for frame in range(10):
        (track,) = tracker.update(0.1 * frame, [car(4.0, 0.5)])
    # The car is now too close to touch the road in the image: the range node reports the
    # bound (5.9 m) with CUT_OFF_BOTTOM. The track must stay near 4 m, following laterally.
    for frame in range(10, 15):
        (track,) = tracker.update(0.1 * frame,
                                  [car(5.9, 0.8, status=STATUS_CUT_OFF_BOTTOM)])
    assert track.longitudinal_m == pytest.approx(4.0, abs=0.3)
    assert track.lateral_m == pytest.approx(0.8, abs=0.1)
    assert track.state == STATE_CONFIRMED


def test_cut_off_range_pulls_a_track_that_is_too_far():
    tracker = make_tracker()
    for frame in range(10):
        tracker.update(0.1 * frame, [car(8.0)])
    # The object cannot be farther than the bound: the track moves towards it.
    (track,) = tracker.update(1.0, [car(7.8, status=STATUS_CUT_OFF_BOTTOM)])
    assert track.longitudinal_m < 7.95


def test_absolute_velocity_only_with_ego_speed():
    tracker = make_tracker()
    for frame in range(20):
        t = 0.1 * frame
        (track,) = tracker.update(t, [car(30.0 - 10.0 * t)], ego_speed_mps=10.0)
    assert track.absolute_velocity_valid
    assert track.absolute_velocity_longitudinal_mps == pytest.approx(0.0, abs=0.1)
    (track,) = tracker.update(2.0, [car(10.0)])
    assert not track.absolute_velocity_valid


def test_position_std_is_the_largest_axis():
    tracker = make_tracker()
    (track,) = tracker.update(0.0, [car(40.0, 0.0)])
    # hypot(k d^2, f d) = hypot(1.6, 1.0) m along x, far more than 0.175 m along y.
    assert track.position_std_m == pytest.approx(np.hypot(0.001 * 40.0 ** 2, 0.025 * 40.0))


@pytest.mark.parametrize('second_chance_gate_chi2, ids', [(40.0, 1), (13.82, 2)])
def test_one_frame_outlier_does_not_split_a_track(second_chance_gate_chi2, ids):
    # The lead car of KITTI 0052 in miniature: steady at 5 m, one box 0.7 m short, then a
    # detection beyond the pulled track's gate. Without the second round: a duplicate.
    # Sharp noise (the old 0.05 m floor): with the default 0.3 m the 0.7 m jump stays
    # inside the first gate, and the second round is not needed here.
    tracker = make_tracker(TrackerConfig(second_chance_gate_chi2=second_chance_gate_chi2,
                                         longitudinal_std_min_m=0.05))
    seen = set()
    for frame, x in enumerate([5.0] * 10 + [4.3, 5.3, 5.0, 5.0]):
        seen |= {t.id for t in tracker.update(0.1 * frame, [car(x)])}
    assert len(seen) == ids


@pytest.mark.parametrize('field, value', [('method', 'nearest'), ('gate_chi2', 0.0),
                                          ('max_missed_frames', -1),
                                          ('confirmation_updates', 0),
                                          ('max_ego_speed_mps', 0.0),
                                          ('max_time_gap_s', float('nan'))])
def test_bad_configuration_names_the_setting(field, value):
    with pytest.raises(ValueError, match=field):
        make_tracker(TrackerConfig(**{field: value}))


def test_state_values_match_the_message():
    from safedrive_msgs.msg import Track
    assert (STATE_TENTATIVE, STATE_CONFIRMED, STATE_COASTING) == (
        Track.STATE_TENTATIVE, Track.STATE_CONFIRMED, Track.STATE_COASTING)


def _steady_then(xs, config=None, period_s=0.1):
    tracker = make_tracker(config)
    for frame, x in enumerate(xs):
        (track,) = tracker.update(period_s * frame, [car(x)])
    return track


def test_velocity_std_grows_when_innovations_exceed_the_noise_model():
    # A car 5 m ahead, steady, then range jumps of +-1.2 m (box-bottom jitter on KITTI
    # 0052): the model std (0.3 m floor) cannot explain them, so the reported velocity
    # std grows; steady measurements leave it at the filter's own value.
    steady = [5.0] * 30
    jumpy = steady + [6.2, 5.0, 3.8, 5.0, 6.2]
    filter_only = TrackerConfig(consistency_window_updates=0)
    assert _steady_then(steady).velocity_longitudinal_std_mps == pytest.approx(
        _steady_then(steady, filter_only).velocity_longitudinal_std_mps)
    inflated = _steady_then(jumpy).velocity_longitudinal_std_mps
    model = _steady_then(jumpy, filter_only).velocity_longitudinal_std_mps
    assert inflated > 2.0 * model
    # The filter state itself is the same with or without the check.
    assert _steady_then(jumpy).velocity_longitudinal_mps == pytest.approx(
        _steady_then(jumpy, filter_only).velocity_longitudinal_mps)


def test_velocity_std_scale_stays_near_one_under_the_model_noise():
    rng = np.random.default_rng(3)
    config = TrackerConfig()
    ratios = []
    for _ in range(20):
        xs = 20.0 + rng.normal(0.0, np.hypot(0.4, 0.5), 40)   # the model's std at 20 m
        ratios.append(_steady_then(xs).velocity_longitudinal_std_mps
                      / _steady_then(xs, TrackerConfig(consistency_window_updates=0))
                      .velocity_longitudinal_std_mps)
    assert config.consistency_window_updates == 5
    assert np.median(ratios) < 1.2
