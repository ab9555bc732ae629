# SPDX-License-Identifier: Apache-2.0
"""The paper's Euclidean tracker, kept for comparison."""
import pytest

from safedrive_common.scenarios import Measurement
from safedrive_tracker.core import make_tracker, STATE_COASTING, TrackerConfig


def car(x, y=0.0, cls='Car'):
    return Measurement(cls, x, y)


@pytest.fixture
def tracker():
    return make_tracker(TrackerConfig(method='euclidean'))


def test_detection_joins_the_first_stored_object_within_the_gates(tracker):
    first, second = tracker.update(0.0, [car(20.0, 0.0), car(25.0, 0.5)])
    # 24 m is nearer the second object, but the first is within 6 m / 1 m and comes first.
    tracks = tracker.update(0.1, [car(24.0, 0.4)])
    updated = [t for t in tracks if t.missed_frames == 0]
    assert [t.id for t in updated] == [first.id]


def test_outside_the_lateral_gate_is_a_new_object(tracker):
    (first,) = tracker.update(0.0, [car(20.0, 0.0)])
    tracks = tracker.update(0.1, [car(20.0, 1.2)])
    assert len(tracks) == 2 and first.id in [t.id for t in tracks]


def test_custom_gates_are_used():
    tracker = make_tracker(TrackerConfig(method='euclidean', euclidean_lateral_gate_m=2.0))
    (first,) = tracker.update(0.0, [car(20.0, 0.0)])
    (track,) = tracker.update(0.1, [car(20.0, 1.2)])
    assert track.id == first.id


def test_purged_after_three_unseen_frames(tracker):
    tracker.update(0.0, [car(20.0)])
    for frame in (1, 2):
        (track,) = tracker.update(0.1 * frame, [])
        assert track.state == STATE_COASTING and track.missed_frames == frame
    assert tracker.update(0.3, []) == []


def test_velocity_is_a_difference_over_real_time(tracker):
    tracker.update(10.0, [car(20.0, 1.0)])
    tracker.update(10.1, [])                      # missed: 0.2 s between the positions
    (track,) = tracker.update(10.2, [car(19.0, 1.1)])
    assert track.velocity_longitudinal_mps == pytest.approx(-5.0)
    assert track.velocity_lateral_mps == pytest.approx(0.5)
    assert track.velocity_longitudinal_std_mps > 0.0


def test_first_sighting_has_unknown_velocity(tracker):
    (track,) = tracker.update(0.0, [car(20.0)])
    assert track.velocity_longitudinal_mps == 0.0
    assert track.velocity_longitudinal_std_mps == float('inf')


def test_stamp_going_back_resets():
    messages = []
    tracker = make_tracker(TrackerConfig(method='euclidean'), log=messages.append)
    tracker.update(5.0, [car(20.0)])
    (track,) = tracker.update(1.0, [car(20.0)])
    assert messages and track.velocity_longitudinal_mps == 0.0
