# SPDX-License-Identifier: Apache-2.0
"""Bounded, validated input (issue 15 item 7) and the camera-matched lifecycle (issue 16)."""
import math
import resource

import numpy as np
import pytest
from safedrive_common.field_of_view import FieldOfView
from safedrive_common.scenarios import Measurement
from safedrive_tracker.core import make_tracker, STATE_CONFIRMED, TrackerConfig

KITTI_P = np.array([[721.5377, 0.0, 609.5593, 44.85728], [0.0, 721.5377, 172.854, 0.2163791],
                    [0.0, 0.0, 1.0, 0.002745884]])


def car(x, y=0.0, cls='Car'):
    return Measurement(cls, x, y)


@pytest.mark.parametrize('speed', [float('nan'), float('inf'), -float('inf'), 300.0, -80.0])
def test_implausible_ego_speed_gives_no_absolute_velocity(speed):
    messages = []
    tracker = make_tracker(log=messages.append)
    for frame in range(3):
        (track,) = tracker.update(0.1 * frame, [car(20.0)], ego_speed_mps=speed)
    assert not track.absolute_velocity_valid
    assert track.absolute_velocity_longitudinal_mps == 0.0
    assert len(messages) == 1 and 'max_ego_speed_mps' in messages[0]   # logged once
    (track,) = tracker.update(0.3, [car(20.0)], ego_speed_mps=30.0)
    assert track.absolute_velocity_valid


def test_too_many_objects_keeps_the_nearest_and_says_so():
    messages = []
    tracker = make_tracker(TrackerConfig(max_objects_per_message=5), log=messages.append)
    tracks = tracker.update(0.0, [car(10.0 + 3.0 * i, 0.0) for i in range(12)][::-1])
    assert sorted(t.longitudinal_m for t in tracks) == pytest.approx([10, 13, 16, 19, 22])
    assert 'max_objects_per_message' in messages[0] and '12 usable objects' in messages[0]


def test_ten_thousand_objects_stay_bounded_in_memory():
    # The old tracker built (N, M, 2, 2) float64 temporaries: 10,000 tracks against
    # 10,000 detections needed 3.2 GB and died with MemoryError. Now at most
    # max_objects_per_message objects are tracked, and the association cost is computed
    # in blocks, so even a raised limit needs no N x M x 2 x 2 array.
    x, y = np.meshgrid(np.linspace(5.0, 80.0, 100), np.linspace(-40.0, 40.0, 100))
    flood = [car(a, b) for a, b in zip(x.ravel(), y.ravel())]     # 0.76 x 0.81 m apart
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    tracker = make_tracker(TrackerConfig(max_objects_per_message=2_000))
    tracker.update(0.0, flood)
    tracks = tracker.update(0.1, flood)
    grown_mb = (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before) / 1024
    assert len(tracks) == 2_000
    assert grown_mb < 500, f'peak memory grew by {grown_mb:.0f} MB'


def test_duplicate_detections_make_one_track():
    tracker = make_tracker()
    for frame in range(5):
        tracks = tracker.update(0.1 * frame, [car(20.0, 1.0), car(20.1, 1.05),
                                              car(20.0, 1.0), car(26.0, 1.0)])
    assert len(tracks) == 2 and all(t.state == STATE_CONFIRMED for t in tracks)


def test_two_pedestrians_side_by_side_are_not_duplicates():
    tracker = make_tracker()
    for frame in range(5):
        tracks = tracker.update(0.1 * frame, [car(12.0, 0.0, 'Pedestrian'),
                                              car(12.0, 0.6, 'Pedestrian')])
    assert len(tracks) == 2


def test_track_leaving_the_field_of_view_is_deleted_at_once():
    # An overtaken car slides out of the image to the right. The old tracker coasted it
    # for 8 frames outside the view (false positives on KITTI).
    tracker = make_tracker()
    tracker.set_field_of_view(FieldOfView.from_projection(KITTI_P, 1242, (-1.65, 0.0)))
    for frame in range(10):
        tracks = tracker.update(0.1 * frame, [car(12.0 - 1.0 * frame, -6.0)])
    assert len(tracks) == 1 and tracks[0].state == STATE_CONFIRMED
    # x = 2 m, y = -6 m: 54 deg to the right, outside the 41 deg view: no detection, gone.
    assert tracker.update(1.0, []) == []
    # A car just missed once inside the view coasts as before.
    for frame in range(11, 15):
        tracker.update(0.1 * frame, [car(30.0, 0.0)])
    (track,) = tracker.update(1.5, [])
    assert track.missed_frames == 1


def test_track_beyond_the_ranging_limit_is_deleted():
    tracker = make_tracker(TrackerConfig(max_range_m=80.0))
    for frame in range(10):
        tracker.update(0.1 * frame, [car(75.0 + 1.0 * frame)])   # receding at 10 m/s
    # Predicted past 80 m: ranging would mark it BEYOND_MAX_RANGE, it cannot be updated.
    assert tracker.update(1.0, []) == []


@pytest.mark.parametrize('speed_mps', [5.0, 10.0, 15.0])
def test_crossing_traffic_up_to_15_mps_keeps_one_track(speed_mps):
    # A car crossing 25 m ahead, measured every frame with the model's noise. The old
    # initial lateral velocity std (2 m/s) lost it above ~10 m/s.
    rng = np.random.default_rng(1)
    tracker = make_tracker()
    ids, confirmed = set(), 0
    for frame in range(20):
        y = 12.0 - speed_mps * 0.1 * frame
        tracks = tracker.update(0.1 * frame, [car(25.0 + rng.normal(0, 0.7),
                                                  y + rng.normal(0, 0.15))])
        ids |= {t.id for t in tracks}
        confirmed += any(t.state == STATE_CONFIRMED for t in tracks)
    assert len(ids) == 1
    assert confirmed >= 18
    assert tracks[0].velocity_lateral_mps == pytest.approx(-speed_mps, abs=1.5)


def test_change_of_visible_face_keeps_the_track_and_its_velocity():
    # A parked car passed at 10 m/s on the right: its rear face (x, -3) until the side
    # becomes the nearer face, where the measured point jumps forward by half a length
    # and towards us by half a width (KITTI 0007, frame 155). Velocity stays -10 m/s.
    tracker = make_tracker()
    ids = set()
    for frame in range(16):
        centre_x = 12.0 - 1.0 * frame
        rear = (centre_x - 1.95, -3.0)
        side = (centre_x, -3.0 + 0.815)
        x, y = rear if math.hypot(*rear) <= math.hypot(*side) else side
        (track,) = tracker.update(0.1 * frame, [car(x, y)])
        ids.add(track.id)
    assert (x, y) == side            # the face did change
    assert len(ids) == 1
    assert track.velocity_longitudinal_mps == pytest.approx(-10.0, abs=0.5)
    assert track.velocity_lateral_mps == pytest.approx(0.0, abs=0.5)


def test_queue_of_cars_5_m_apart_at_40_m_keeps_its_identities():
    # Two cars in the ego lane 40 and 45 m ahead, closing at 3 m/s, ranged with 1.5 m
    # longitudinal sigma (ranging's at 40 m with the height cue) as ranging reports it.
    # Single detections may cross; each track's filtered position must stay on its car.
    rng = np.random.default_rng(4)
    tracker = make_tracker()
    owner, swaps = {}, 0
    for frame in range(60):
        t = 0.1 * frame
        truth = np.array([40.0, 45.0]) - 3.0 * t
        detections = [Measurement('Car', x + rng.normal(0, 1.5), rng.normal(0, 0.2),
                                  longitudinal_std_m=1.5, lateral_std_m=0.2) for x in truth]
        for track in tracker.update(t, detections[::-1] if frame % 3 else detections):
            if track.state == STATE_CONFIRMED and frame >= 5:
                car_index = int(np.argmin(np.abs(truth - track.longitudinal_m)))
                swaps += owner.setdefault(track.id, car_index) != car_index
                owner[track.id] = car_index
    assert sorted(owner.values()) == [0, 1]
    assert swaps == 0
