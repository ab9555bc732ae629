# SPDX-License-Identifier: Apache-2.0
"""safedrive-viz in its own process over real DDS (loopback); rclpy in this process."""
import contextlib
import math
import time

import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from safedrive_common.qos import RESULT_QOS
from safedrive_common.stamps import ns_to_stamp, stamp_to_ns
from safedrive_common.testing import ManagedProcess, RosPeer, venv_script
from safedrive_msgs.msg import (Danger, DangerObject, Detection2D, Detection2DArray, Track,
                                TrackArray)
from safedrive_viz import overlay
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import ImageMarker, Marker, MarkerArray

TIMEOUT_S = 40.0
STAMP_NS = 1317042000_000000000
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


class Peer(RosPeer):

    def __init__(self):
        super().__init__('viz_test_peer', TIMEOUT_S)
        node = self.node
        self.detections = node.create_publisher(Detection2DArray, 'detections', RESULT_QOS)
        self.tracks = node.create_publisher(TrackArray, 'tracks', RESULT_QOS)
        self.danger = node.create_publisher(Danger, 'danger', RESULT_QOS)
        self.got = {'image': [], 'markers': [], 'tf': []}
        node.create_subscription(ImageMarker, 'viz/image_markers', self.got['image'].append,
                                 RESULT_QOS)
        node.create_subscription(MarkerArray, 'viz/tracks', self.got['markers'].append,
                                 RESULT_QOS)
        node.create_subscription(TFMessage, '/tf_static', self.got['tf'].append, LATCHED)

    def send(self, stamp_ns, tracks, danger):
        header_stamp = ns_to_stamp(stamp_ns)
        detection = Detection2D(class_name='Car', center_x=150.0, center_y=190.0,
                                size_x=100.0, size_y=80.0)
        msg = Detection2DArray(detections=[detection])
        msg.header.stamp, msg.header.frame_id = header_stamp, 'camera_optical_frame'
        self.detections.publish(msg)
        out = TrackArray(tracks=tracks)
        out.header.stamp, out.header.frame_id = header_stamp, 'base_link'
        self.tracks.publish(out)
        if danger is not None:
            danger.header.stamp, danger.header.frame_id = header_stamp, 'base_link'
            self.danger.publish(danger)


def car_track(track_id, longitudinal_m, missed=0):
    track = Track(id=track_id, class_name='Car', state=Track.STATE_CONFIRMED,
                  longitudinal_m=longitudinal_m, lateral_m=-0.5, length_m=4.2, width_m=1.8,
                  missed_frames=missed)
    track.last_measurement.detection = Detection2D(class_name='Car', center_x=150.0,
                                                   center_y=190.0, size_x=100.0, size_y=80.0)
    return track


def handshake(peer):
    """Send a probe frame until it is drawn: that our writers count viz's readers as
    matched does not mean viz's readers have matched our writers (a volatile reader drops
    what comes before), so a frame sent at once can be lost. Its status (invalid,
    'connection probe') differs from every test frame's, so no rate limit skips those."""
    probe = Danger(valid=False, invalid_reason='connection probe')
    deadline = time.monotonic() + TIMEOUT_S
    while not peer.got['markers'] and time.monotonic() < deadline:
        peer.send(STAMP_NS - 10_000_000_000, [car_track(1, 30.0)], probe)
        time.sleep(0.2)
    assert peer.got['markers'], 'viz never drew the probe frame'
    time.sleep(0.3)   # the probe's repeats drain
    for received in peer.got.values():
        if received is not peer.got['tf']:
            received.clear()


@contextlib.contextmanager
def running_viz(*parameters):
    """The viz node (with `-p name:=value` parameters) and a connected peer."""
    args = ['--ros-args', *[a for p in parameters for a in ('-p', p)]] if parameters else []
    with ManagedProcess([venv_script('safedrive-viz'), *args], name='viz') as process:
        peer = Peer()
        try:
            peer.wait_connected([peer.detections, peer.tracks, peer.danger],
                                ['viz/image_markers', 'viz/tracks'])
            handshake(peer)
            yield peer, process
        finally:
            peer.close()


@pytest.fixture
def viz():
    with running_viz() as running:
        yield running


def test_a_frame_becomes_image_markers_3d_markers_and_the_camera_tf(viz):
    peer, process = viz
    danger = Danger(valid=True, max_danger=8.0, objects=[
        DangerObject(track_id=7, class_name='Car', danger=8.0)])
    peer.send(STAMP_NS, [car_track(7, 12.3), car_track(9, 25.0, missed=2)], danger)
    peer.wait_until(lambda: peer.got['image'] and peer.got['markers'] and peer.got['tf'],
                    'image markers, markers and /tf_static')
    image = peer.got['image'][0]
    assert stamp_to_ns(image.header.stamp) == STAMP_NS
    assert image.header.frame_id == 'camera_optical_frame'
    assert image.type == ImageMarker.LINE_LIST and len(image.points) % 2 == 0
    assert len(image.outline_colors) == len(image.points)
    red = overlay.danger_rgb(8.0)
    coloured = [p for p, c in zip(image.points, image.outline_colors)
                if (c.r, c.g, c.b) == pytest.approx(red)]
    label = overlay.text_segments('#7 12.3m D8.0', 100.0, 147.0, 12.0)
    assert len(coloured) == 2 * (4 + len(label)), 'box + label of track 7 in its D colour'
    markers = peer.got['markers'][0].markers
    assert markers[0].action == Marker.DELETEALL
    cubes = {m.id: m for m in markers if m.ns == 'tracks'}
    texts = {m.id: m.text for m in markers if m.ns == 'labels'}
    assert set(cubes) == {7, 9} and cubes[7].header.frame_id == 'base_link'
    assert cubes[7].pose.position.x == pytest.approx(12.3 + 2.1)
    assert (cubes[7].color.r, cubes[7].color.g) == pytest.approx(red[:2])
    assert texts == {7: 'Car #7 12.3m D8.0', 9: 'Car #9 25.0m D?'}
    [edge] = peer.got['tf'][0].transforms
    assert (edge.header.frame_id, edge.child_frame_id) == ('base_link', 'camera_optical_frame')
    assert edge.transform.translation.z == pytest.approx(1.65)


def test_invalid_danger_is_drawn_as_unknown_and_bad_values_do_not_kill_it(viz):
    peer, process = viz
    bad = car_track(3, math.nan)
    bad.last_measurement.detection.size_x = math.inf
    peer.send(STAMP_NS, [bad, car_track(4, 8.0)],
              Danger(valid=False, invalid_reason='stale tracks'))
    peer.wait_until(lambda: peer.got['markers'], 'markers')
    texts = {m.id: m.text for m in peer.got['markers'][0].markers if m.ns == 'labels'}
    assert texts == {4: 'Car #4 8.0m D?'}
    status = overlay.text_segments('INVALID: stale tracks', 6.0, 22.0, 16.0)
    red = [p for p, c in zip(peer.got['image'][0].points, peer.got['image'][0].outline_colors)
           if (c.r, c.g, c.b) == pytest.approx((1.0, 0.2, 0.2))]
    assert len(red) == 2 * len(status)
    peer.send(STAMP_NS + 100_000_000, [car_track(4, 7.5)], None)   # no danger: kept
    assert process.process.poll() is None, process.output()


def valid_danger():
    return Danger(valid=True, max_danger=2.0,
                  objects=[DangerObject(track_id=7, class_name='Car', danger=2.0)])


def drawn_stamps(peer):
    return [stamp_to_ns(m.header.stamp) for m in list(peer.got['image'])]


def test_max_rate_hz_skips_frames_that_come_sooner_but_never_a_change_of_status():
    with running_viz('max_rate_hz:=1.0') as (peer, process):
        burst = [STAMP_NS + i * 33_000_000 for i in range(4)]   # 30 fps, within 0.1 s
        for stamp in burst:
            peer.send(stamp, [car_track(7, 12.0)], valid_danger())
        peer.wait_until(lambda: peer.got['markers'], 'the first frame drawn')
        invalid = STAMP_NS + 200_000_000
        peer.send(invalid, [car_track(7, 11.9)], Danger(valid=False, invalid_reason='stale'))
        peer.wait_until(lambda: invalid in drawn_stamps(peer), 'the change of status drawn')
        time.sleep(1.2)   # longer than the 1 s period: the next frame is due again
        later = STAMP_NS + 300_000_000
        peer.send(later, [car_track(7, 11.8)], Danger(valid=False, invalid_reason='stale'))
        peer.wait_until(lambda: later in drawn_stamps(peer), 'the frame after the period')
        time.sleep(0.3)
        # Of the burst only the first (the rest came within the period, same status).
        assert drawn_stamps(peer) == [burst[0], invalid, later], process.output()
        assert len(peer.got['markers']) == 3


def test_max_rate_hz_zero_draws_every_frame():
    with running_viz('max_rate_hz:=0.0') as (peer, process):
        burst = [STAMP_NS + i * 33_000_000 for i in range(4)]
        for stamp in burst:
            peer.send(stamp, [car_track(7, 12.0)], valid_danger())
        peer.wait_until(lambda: len(peer.got['image']) == len(burst), 'every frame drawn')
        assert drawn_stamps(peer) == burst


def test_a_negative_max_rate_is_refused_naming_the_parameter():
    with ManagedProcess([venv_script('safedrive-viz'), '--ros-args', '-p',
                         'max_rate_hz:=-1.0'], name='viz') as process:
        assert process.process.wait(30) == 2
    assert 'parameter max_rate_hz' in process.output() and 'out of range' in process.output()
