# SPDX-License-Identifier: Apache-2.0
"""safedrive-danger in its own process over real DDS (loopback), rclpy in this process."""
import math
import time

from geometry_msgs.msg import TwistStamped
import pytest
from rosgraph_msgs.msg import Clock
from safedrive_common.qos import DANGER_QOS, RESULT_QOS, STATE_PUBLISHER_QOS
from safedrive_common.stamps import ns_to_stamp, stamp_to_ns
from safedrive_common.testing import ManagedProcess, RosPeer, venv_script
from safedrive_msgs.msg import Danger, Track, TrackArray

TIMEOUT_S = 30.0                  # generous: 2 cores shared by many
KITTI_STAMP_NS = 1317042000_000000000     # September 2011, like the KITTI raw drives


class Graph(RosPeer):
    def __init__(self):
        super().__init__('danger_test', TIMEOUT_S)
        self.tracks = self.node.create_publisher(TrackArray, 'tracks', RESULT_QOS)
        self.twist = self.node.create_publisher(TwistStamped, 'vehicle/twist',
                                                STATE_PUBLISHER_QOS)
        self.clock = self.node.create_publisher(Clock, '/clock', 10)
        self.received = []
        self.node.create_subscription(Danger, 'danger', self.received.append, DANGER_QOS)

    def wait_connected(self):
        super().wait_connected([self.tracks, self.twist], ['danger'])

    def publish_twist(self, stamp_ns, speed):
        msg = TwistStamped()
        msg.header.stamp = ns_to_stamp(stamp_ns)
        msg.twist.linear.x = speed
        self.twist.publish(msg)

    def publish_clock(self, stamp_ns):
        self.clock.publish(Clock(clock=ns_to_stamp(stamp_ns)))

    def publish_tracks(self, stamp_ns, tracks):
        msg = TrackArray(tracks=tracks)
        msg.header.stamp, msg.header.frame_id = ns_to_stamp(stamp_ns), 'base_link'
        self.tracks.publish(msg)

    def wait_for(self, predicate, what):
        deadline = time.monotonic() + TIMEOUT_S
        seen = 0
        while time.monotonic() < deadline:
            for msg in self.received[seen:]:
                if predicate(msg):
                    return msg
            seen = len(self.received)
            time.sleep(0.05)
        raise TimeoutError(f'no danger message {what}; last: {self.received[-3:]}')


@pytest.fixture
def graph():
    g = Graph()
    yield g
    g.close()


def track(track_id, x, y, vx, state=Track.STATE_CONFIRMED, cls='Car'):
    return Track(id=track_id, class_name=cls, state=state, longitudinal_m=x, lateral_m=y,
                 velocity_longitudinal_mps=vx)


def at(msg, stamp_ns):
    return stamp_to_ns(msg.header.stamp) == stamp_ns


def test_danger_every_frame_and_invalid_when_inputs_are_stale(graph):
    # A KITTI replay as the graph runs it: use_sim_time, the player's /clock.
    with ManagedProcess([venv_script('safedrive-danger'), '--ros-args',
                         '-p', 'tracks_timeout_s:=1.0', '-p', 'use_sim_time:=true']) as node:
        node.wait_for_line('ready', timeout=TIMEOUT_S)
        graph.wait_connected()
        waiting = graph.wait_for(lambda m: not m.valid, 'before the first tracks')
        assert 'no tracks received yet' in waiting.invalid_reason

        # A car 10 m ahead closing at 10 m/s: TTC 1 s -> EBA. The twist is 30 ms older
        # than the image, as on KITTI where oxts and camera are stamped apart.
        t0 = KITTI_STAMP_NS
        deadline = time.monotonic() + TIMEOUT_S     # the node's /clock subscription
        while time.monotonic() < deadline and graph.clock.get_subscription_count() == 0:
            time.sleep(0.05)
        for _ in range(10):       # the node clock follows /clock before the first tracks
            graph.publish_clock(t0)
            time.sleep(0.05)
        closing = track(42, 10.0, 0.1, -10.0)
        parked = track(7, 20.0, 7.0, -10.0, state=Track.STATE_TENTATIVE)
        broken = track(9, math.nan, 0.0, -10.0)
        for i in range(5):
            graph.publish_twist(t0 + i * 100_000_000 - 30_000_000, 10.0)
        time.sleep(0.5)           # the speeds are in before the first tracks
        for i in range(5):
            graph.publish_clock(t0 + i * 100_000_000)
            graph.publish_tracks(t0 + i * 100_000_000, [closing, parked, broken])
            time.sleep(0.05)
        # (the watchdog's 'no tracks received yet' is stamped with the node clock: t0 too)
        frame = graph.wait_for(lambda m: at(m, t0) and 'no tracks' not in m.invalid_reason,
                               'for the first frame')
        assert frame.valid and frame.invalid_reason == '', frame.invalid_reason
        assert frame.header.frame_id == 'base_link'
        assert frame.profile == 'default' and frame.ego_speed_mps == 10.0
        assert frame.ego_speed_valid
        # 2011 stamps on a 2011 /clock: fresh, nothing skipped.
        assert list(frame.skipped_criteria) == []
        assert frame.max_danger_track_id == 42 and frame.max_danger == 10.0
        assert frame.haptic_level == Danger.LEVEL_EBA
        assert [o.track_id for o in frame.objects] == [42, 7, 9]
        assert frame.objects[0].ttc_s == pytest.approx(1.0)
        assert frame.objects[0].in_path and frame.objects[0].closing_speed_mps == 10.0
        assert frame.objects[0].time_to_impact_s == pytest.approx(1.0)
        assert frame.objects[1].danger == 0.0          # tentative: not evaluated
        assert frame.objects[2].danger == 0.0          # NaN position: ignored, no crash
        graph.wait_for(lambda m: at(m, t0 + 400_000_000), 'for the fifth frame')

        # Tracks 2 s after the newest speed: no ego speed, yet relative motion decides.
        stale_ns = t0 + 2_400_000_000
        graph.publish_clock(stale_ns)
        time.sleep(0.1)
        graph.publish_tracks(stale_ns, [closing])
        degraded = graph.wait_for(lambda m: at(m, stale_ns), 'for the degraded frame')
        assert degraded.valid and not degraded.ego_speed_valid
        assert degraded.ego_speed_mps == 0.0
        assert degraded.haptic_level == Danger.LEVEL_EBA       # 10 m, closing at 10 m/s
        skipped = [c.split(':')[0] for c in degraded.skipped_criteria]
        assert skipped[0] == 'ego_speed' and 'older than the tracks' in \
            degraded.skipped_criteria[0]
        assert {'headway', 'standstill', 'lead_stop'} <= set(skipped)
        node.wait_for_line('danger DEGRADED (no ego speed)', timeout=TIMEOUT_S)
        # An implausible speed is refused, not used.
        graph.publish_twist(stale_ns, 300.0)
        refused_ns = stale_ns + 100_000_000
        graph.publish_clock(refused_ns)
        graph.publish_tracks(refused_ns, [closing])
        refused = graph.wait_for(lambda m: at(m, refused_ns), 'after a 300 m/s twist')
        assert not refused.ego_speed_valid
        node.wait_for_line('implausible', timeout=TIMEOUT_S)

        # Tracks stop: the watchdog publishes invalid frames on the data clock.
        silent = graph.wait_for(lambda m: 'no tracks for' in m.invalid_reason,
                                'after the tracks stopped')
        assert not silent.valid and stamp_to_ns(silent.header.stamp) > stale_ns
        assert silent.header.frame_id == 'base_link'
        node.wait_for_line('danger INVALID: no tracks for', timeout=TIMEOUT_S)
        assert node.process.poll() is None


def test_tracks_behind_the_node_clock_are_stale(graph):
    # 3 s of allowed delay: a loaded test machine must not make fresh tracks look stale.
    with ManagedProcess([venv_script('safedrive-danger'), '--ros-args',
                         '-p', 'max_tracks_delay_s:=3.0']) as node:
        node.wait_for_line('ready', timeout=TIMEOUT_S)
        graph.wait_connected()
        old_ns = time.time_ns() - 10_000_000_000          # 10 s behind a live clock
        deadline = time.monotonic() + TIMEOUT_S
        while time.monotonic() < deadline and not any(at(m, old_ns)
                                                      for m in graph.received):
            graph.publish_tracks(old_ns, [track(1, 10.0, 0.0, -10.0)])
            time.sleep(0.2)
        stale = graph.wait_for(lambda m: at(m, old_ns), 'for the old tracks')
        assert not stale.valid and 'older than the node clock' in stale.invalid_reason
        sent = []
        while time.monotonic() < deadline and not any(
                m.valid for m in graph.received if stamp_to_ns(m.header.stamp) in sent):
            sent.append(time.time_ns())
            graph.publish_tracks(sent[-1], [track(1, 10.0, 0.0, -10.0)])
            time.sleep(0.2)
        fresh = graph.wait_for(lambda m: stamp_to_ns(m.header.stamp) in sent and m.valid,
                               'for fresh tracks')
        assert not fresh.ego_speed_valid and fresh.skipped_criteria
        assert fresh.haptic_level == Danger.LEVEL_EBA
        # By default (strict) a 2011 stamp without use_sim_time is stale, with the reason.
        graph.publish_tracks(KITTI_STAMP_NS, [track(1, 10.0, 0.0, -10.0)])
        kitti = graph.wait_for(lambda m: at(m, KITTI_STAMP_NS), 'for the 2011 tracks')
        assert not kitti.valid and 'older than the node clock' in kitti.invalid_reason


def test_bad_parameter_stops_the_node_with_a_clear_message():
    with ManagedProcess([venv_script('safedrive-danger'), '--ros-args',
                         '-p', 'ttc_levels_s:=[1.0, 2.0, 3.0, 4.0]']) as node:
        assert node.process.wait(TIMEOUT_S) == 2
        node.wait_for_line('ttc_levels_s', timeout=5)
        assert 'decreasing' in node.output()


def test_paper_profile_with_the_test_fallback_speed(graph):
    # No vehicle/twist at all: the (tests only) fallback speed keeps the frames valid.
    with ManagedProcess([venv_script('safedrive-danger'), '--ros-args',
                         '-p', 'profile:=paper', '-p', 'fallback_ego_speed_mps:=10.0']) as node:
        node.wait_for_line('FALLBACK ego speed', timeout=TIMEOUT_S)
        graph.wait_connected()
        sent = []                  # fresh stamps (strict node clock check), until one is in
        deadline = time.monotonic() + TIMEOUT_S
        while time.monotonic() < deadline and not any(
                m.valid for m in graph.received if stamp_to_ns(m.header.stamp) in sent):
            sent.append(time.time_ns())
            graph.publish_tracks(sent[-1], [track(3, 10.0, 0.0, 0.0)])
            time.sleep(0.2)
        frame = graph.wait_for(lambda m: stamp_to_ns(m.header.stamp) in sent and m.valid,
                               'for the paper frame')
        assert frame.valid and frame.profile == 'paper' and frame.ego_speed_mps == 10.0
        assert round(frame.max_danger, 1) == 8.2          # the worked value
        assert frame.haptic_level == Danger.LEVEL_2
