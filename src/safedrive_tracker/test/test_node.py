# SPDX-License-Identifier: Apache-2.0
"""safedrive-tracker in its own process over real DDS (loopback); rclpy in this process."""
from dataclasses import asdict
from pathlib import Path
import time

from geometry_msgs.msg import TwistStamped
import pytest
from safedrive_common.params import file_section
from safedrive_common.qos import RESULT_QOS, STATE_PUBLISHER_QOS
from safedrive_common.stamps import ns_to_stamp, stamp_to_ns
from safedrive_common.testing import ManagedProcess, RosPeer, venv_script
from safedrive_msgs.msg import RangedObject, RangedObjectArray, Track, TrackArray
from safedrive_tracker.core import TrackerConfig
from safedrive_tracker.node import NODE_PARAMETERS
from sensor_msgs.msg import CameraInfo

PARAMS = Path(__file__).resolve().parents[1] / 'config' / 'params.yaml'
TIMEOUT_S = 40.0                      # generous: two cores shared by many processes
START_NS = 1317042000_000000000       # a September 2011 stamp, like the KITTI drives
PERIOD_NS = 103_500_000               # KITTI camera period


class Peer(RosPeer):
    """Publishes ranged_objects and vehicle/twist, collects tracks."""

    def __init__(self):
        super().__init__('tracker_test_peer', TIMEOUT_S)
        self.ranged = self.node.create_publisher(RangedObjectArray, 'ranged_objects',
                                                 RESULT_QOS)
        self.twist = self.node.create_publisher(TwistStamped, 'vehicle/twist',
                                                STATE_PUBLISHER_QOS)
        self.camera_info = self.node.create_publisher(CameraInfo, 'camera/camera_info',
                                                      STATE_PUBLISHER_QOS)
        self.received = {}
        self.node.create_subscription(
            TrackArray, 'tracks',
            lambda msg: self.received.setdefault(stamp_to_ns(msg.header.stamp), msg),
            RESULT_QOS)

    def wait_connected(self):
        super().wait_connected([self.ranged, self.twist, self.camera_info], ['tracks'])

    def send(self, stamp_ns, objects, ego_speed_mps=None):
        if ego_speed_mps is not None:
            twist = TwistStamped()
            twist.header.stamp = ns_to_stamp(stamp_ns - 20_000_000)
            twist.twist.linear.x = ego_speed_mps
            self.twist.publish(twist)
        msg = RangedObjectArray(objects=objects)
        msg.header.stamp, msg.header.frame_id = ns_to_stamp(stamp_ns), 'camera_2'
        self.ranged.publish(msg)
        return self.wait_for(stamp_ns)

    def wait_for(self, stamp_ns):
        deadline = time.monotonic() + TIMEOUT_S
        while time.monotonic() < deadline:
            if stamp_ns in self.received:
                return self.received.pop(stamp_ns)
            time.sleep(0.02)
        raise TimeoutError(f'no tracks stamped {stamp_ns}')


@pytest.fixture
def peer():
    p = Peer()
    yield p
    p.close()


def ranged(x, y, status=RangedObject.STATUS_OK, cls='Car', width_px=80.0):
    obj = RangedObject(status=status, longitudinal_m=x, lateral_m=y)
    obj.detection.class_name, obj.detection.size_x = cls, width_px
    return obj


def test_tracks_every_frame_with_stable_ids_velocity_and_resets(peer):
    with ManagedProcess([venv_script('safedrive-tracker'), '--ros-args',
                         '--params-file', str(PARAMS)]) as node:
        node.wait_for_line('ready', timeout=TIMEOUT_S)
        peer.wait_connected()
        ids = set()
        for frame in range(12):
            stamp = START_NS + frame * PERIOD_NS
            x = 20.0 - 2.0 * frame * PERIOD_NS * 1e-9        # closing at 2 m/s
            out = peer.send(stamp, [ranged(x, 0.5, width_px=80.0 + frame),
                                    ranged(30.0, 0.0, status=RangedObject.STATUS_ABOVE_HORIZON),
                                    ranged(float('nan'), 1.0)],
                            ego_speed_mps=10.0)
            assert out.header.frame_id == 'base_link'     # the vehicle frame, not the input's
            (track,) = out.tracks          # ABOVE_HORIZON and NaN ranges are never tracked
            ids.add(track.id)
        assert len(ids) == 1
        assert track.state == Track.STATE_CONFIRMED and track.class_name == 'Car'
        assert track.velocity_longitudinal_mps == pytest.approx(-2.0, abs=0.3)
        assert track.absolute_velocity_valid
        assert track.absolute_velocity_longitudinal_mps == pytest.approx(8.0, abs=0.3)
        assert track.last_measurement.detection.size_x == 91.0   # the box that updated it
        assert track.age_frames == 11 and track.missed_frames == 0
        # The full state covariance (x, y, vx, vy) and the object size go out too.
        assert len(track.covariance) == 16
        assert track.covariance[0] == pytest.approx(track.longitudinal_std_m ** 2)
        assert track.covariance[5] == pytest.approx(track.lateral_std_m ** 2)
        assert 0.0 < track.lateral_std_m < track.longitudinal_std_m < 1.0
        assert track.length_m == pytest.approx(3.9) and track.width_m == pytest.approx(1.63)

        # A frame without detections is published too; the track coasts.
        out = peer.send(START_NS + 12 * PERIOD_NS, [])
        (track,) = out.tracks
        assert track.state == Track.STATE_COASTING and track.missed_frames == 1
        assert track.absolute_velocity_valid                 # twist 0.12 s old: fresh
        out = peer.send(START_NS + 12 * PERIOD_NS + 700_000_000, [ranged(16.0, 0.5)])
        (track,) = out.tracks
        assert track.id in ids and not track.absolute_velocity_valid   # twist 0.84 s old

        # The bag loops: the stamp goes back. A log line, a fresh tracker, no wild speed.
        out = peer.send(START_NS, [ranged(20.0, 0.5)])
        node.wait_for_line('went back', timeout=TIMEOUT_S)
        (track,) = out.tracks
        assert track.id not in ids and track.state == Track.STATE_TENTATIVE
        assert track.velocity_longitudinal_mps == 0.0
        assert peer.send(START_NS + PERIOD_NS, []).header.frame_id == 'base_link'
        # An ego speed that is NaN or implausible (300 m/s) gives no absolute velocity; the
        # old node published absolute_velocity_valid with NaN / 300 m/s in it.
        for frame, speed in ((2, float('nan')), (3, 300.0), (4, float('inf'))):
            out = peer.send(START_NS + frame * PERIOD_NS, [ranged(20.0, 0.5)],
                            ego_speed_mps=speed)
            (track,) = out.tracks
            assert not track.absolute_velocity_valid
        node.wait_for_line('max_ego_speed_mps', timeout=TIMEOUT_S)
        assert node.process.poll() is None


def test_tracks_leaving_the_camera_view_are_deleted(peer):
    # KITTI camera_info (P_rect_02, 1242 px): a car overtaken on the right slides out of
    # the view; unmatched there, it is deleted at once instead of coasting for 0.6 s.
    with ManagedProcess([venv_script('safedrive-tracker'), '--ros-args',
                         '--params-file', str(PARAMS)]) as node:
        node.wait_for_line('ready', timeout=TIMEOUT_S)
        peer.wait_connected()
        info = CameraInfo(width=1242, height=375)
        info.p = [721.5377, 0.0, 609.5593, 44.85728, 0.0, 721.5377, 172.854, 0.2163791,
                  0.0, 0.0, 1.0, 0.002745884]
        peer.camera_info.publish(info)
        node.wait_for_line('field of view from camera_info', timeout=TIMEOUT_S)
        for frame in range(8):
            out = peer.send(START_NS + frame * PERIOD_NS, [ranged(12.0 - frame, -6.0)])
        (track,) = out.tracks
        assert track.state == Track.STATE_CONFIRMED
        # Predicted at x = 3 m, y = -6 m: 50 deg right, outside the 41 deg view.
        assert peer.send(START_NS + 9 * PERIOD_NS, []).tracks == []
        # In view, a missed car coasts.
        for frame in range(10, 14):
            peer.send(START_NS + frame * PERIOD_NS, [ranged(30.0, 0.0)])
        (track,) = peer.send(START_NS + 14 * PERIOD_NS, []).tracks
        assert track.state == Track.STATE_COASTING


def test_bad_parameter_stops_the_node_with_a_clear_message():
    with ManagedProcess([venv_script('safedrive-tracker'), '--ros-args',
                         '-p', 'method:=nearest']) as node:
        assert node.process.wait(TIMEOUT_S) == 2
        line = node.wait_for_line('cannot start', timeout=5)
        assert 'method' in line and 'kalman' in line


def test_params_yaml_holds_the_core_defaults():
    params = file_section(PARAMS, 'tracker')
    expected = asdict(TrackerConfig())
    expected.update({name: default for name, default, _ in NODE_PARAMETERS})
    assert params == expected
