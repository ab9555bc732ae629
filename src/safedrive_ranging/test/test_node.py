# SPDX-License-Identifier: Apache-2.0
"""safedrive-ranging as a real process, talked to over real DDS (loopback only)."""
import math
import time

import numpy as np
import pytest

from safedrive_common.kitti import read_raw_camera_calibration
from safedrive_common.qos import RESULT_QOS, STATE_PUBLISHER_QOS
from safedrive_common.testing import ManagedProcess, publish_until, RosPeer, venv_script
from safedrive_msgs.msg import Detection2D, Detection2DArray, RangedObject, RangedObjectArray
from safedrive_ranging.camera_model import CameraModel, CameraMount
from sensor_msgs.msg import CameraInfo

NODE = venv_script('safedrive-ranging')


@pytest.fixture
def ros_node():
    peer = RosPeer('ranging_test')
    yield peer.node
    peer.close()


def camera_info(P, width=1242, height=375):
    msg = CameraInfo()
    msg.width, msg.height = width, height
    msg.p = [float(v) for v in np.asarray(P).ravel()]
    return msg


def detection(class_name, box):
    x1, y1, x2, y2 = map(float, box)  # ints in float64 fields do not survive DDS
    msg = Detection2D()
    msg.class_name = class_name
    msg.center_x, msg.center_y = (x1 + x2) / 2, (y1 + y2) / 2
    msg.size_x, msg.size_y = x2 - x1, y2 - y1
    return msg


def _ranging_io(ros_node, kitti_dir):
    """(day calibration, received ranged_objects, detections and camera_info publishers)."""
    calibration = read_raw_camera_calibration(
        kitti_dir / 'raw' / '2011_09_26' / 'calib_cam_to_cam.txt')
    received = []
    ros_node.create_subscription(RangedObjectArray, 'ranged_objects', received.append,
                                 RESULT_QOS)
    detections_pub = ros_node.create_publisher(Detection2DArray, 'detections', RESULT_QOS)
    info_pub = ros_node.create_publisher(CameraInfo, 'camera/camera_info', STATE_PUBLISHER_QOS)
    return calibration, received, detections_pub, info_pub


def test_node_ranges_detections_once_it_has_a_valid_camera(ros_node, kitti_dir):
    calibration, received, detections_pub, info_pub = _ranging_io(ros_node, kitti_dir)

    # A board 15 m ahead of the bumper, 0.3 m left, of a car's typical size.
    camera = CameraModel(calibration.P_rect, CameraMount())
    corners = np.array([[15.0, y, z] for y in (0.3 - 0.815, 0.3 + 0.815) for z in (0.0, 1.53)])
    pixels = camera.project_vehicle(corners)
    board = [*pixels.min(axis=0), *pixels.max(axis=0)]
    msg = Detection2DArray()
    msg.header.stamp.sec, msg.header.stamp.nanosec = 42, 7
    msg.header.frame_id = 'camera'
    msg.detections = [detection('Car', board), detection('Car', (np.nan, 200, 300, 250)),
                      detection('Pedestrian', (500, 100, 520, 150)),
                      detection('Spaceship', board),
                      detection('Car', (20000, 200, 20100, 260))]

    with ManagedProcess([NODE, '--ros-args', '-p', 'method:=road_plane']) as node:
        node.wait_for_line('ranging ready', timeout=60)
        publish_until(detections_pub, msg, node, 'keeping the last')
        publish_until(info_pub, camera_info(calibration.P_rect, 0, 0), node,
                      'image size 0x0')
        publish_until(info_pub, camera_info(np.zeros((3, 4))), node, 'focal lengths')
        detections_pub.publish(msg)
        time.sleep(1.0)
        assert received == [], 'published without a valid camera_info'

        # The detections that came before the camera_info are ranged once it arrives,
        # without any new detections message.
        publish_until(info_pub, camera_info(calibration.P_rect), node, 'camera_info received')
        node.wait_for_line('arrived before the camera_info', timeout=10)
        deadline = time.monotonic() + 30
        while not received and time.monotonic() < deadline:
            time.sleep(0.1)
        assert received, node.output()
        node.wait_for_line("unknown class 'Spaceship'", timeout=10)
        node.wait_for_line('invalid detection box (outside the image)', timeout=10)
        # A bad P after a good one is rejected; the good calibration stays in use.
        publish_until(info_pub, camera_info(np.full((3, 4), np.nan)), node,
                      'keeping the previous calibration')
        count = len(received)
        deadline = time.monotonic() + 30
        while len(received) == count and time.monotonic() < deadline:
            detections_pub.publish(msg)
            time.sleep(0.2)
        assert len(received) > count
        assert node.process.poll() is None, node.output()

    out = received[-1]
    assert (out.header.stamp.sec, out.header.stamp.nanosec, out.header.frame_id) == \
        (42, 7, 'base_link')
    assert [o.status for o in out.objects] == [
        RangedObject.STATUS_OK, RangedObject.STATUS_INVALID_BOX,
        RangedObject.STATUS_ABOVE_HORIZON, RangedObject.STATUS_OK,
        RangedObject.STATUS_INVALID_BOX]
    assert out.objects[0].longitudinal_std_m > 0 and out.objects[0].lateral_std_m > 0
    assert out.objects[0].cues_used == RangedObject.CUE_ROAD_CONTACT
    assert out.objects[0].width_m == pytest.approx(1.63, abs=0.05)
    assert out.pitch_source == RangedObjectArray.PITCH_CALIBRATED
    assert out.objects[0].longitudinal_m == pytest.approx(15.0, abs=0.01)
    assert out.objects[0].lateral_m == pytest.approx(0.3, abs=0.01)
    assert out.objects[0].left_ground_point.y > out.objects[0].right_ground_point.y
    assert out.objects[0].detection.class_name == 'Car'
    assert all(math.isnan(o.longitudinal_m) for o in out.objects[1:3])
    assert math.isnan(out.objects[4].lateral_m)


@pytest.mark.parametrize('parameter, value', [
    ('camera_height_m', '-1.0'), ('method', 'magic'), ('max_range_m', 'far')])
def test_bad_parameters_stop_the_node_with_a_clear_message(parameter, value):
    with ManagedProcess([NODE, '--ros-args', '-p', f'{parameter}:={value}']) as node:
        code = node.process.wait(60)
        node.wait_for_line('cannot start', timeout=10)
    assert code == 2
    assert parameter in node.output()


def test_default_node_publishes_sigmas_cues_and_the_pitch_it_used(ros_node, kitti_dir):
    calibration, received, detections_pub, info_pub = _ranging_io(ros_node, kitti_dir)
    camera = CameraModel(calibration.P_rect, CameraMount())
    msg = Detection2DArray()
    msg.header.stamp.sec = 7
    for near_x, y in ((12.0, 0.5), (25.0, -3.0), (40.0, 4.0)):
        corners = np.array([[near_x, y + s * 0.84, z] for s in (-1, 1) for z in (0.0, 1.51)])
        pixels = camera.project_vehicle(corners)
        msg.detections.append(detection('Car', [*pixels.min(axis=0), *pixels.max(axis=0)]))
    with ManagedProcess([NODE]) as node:
        node.wait_for_line('pitch estimated per frame', timeout=60)
        publish_until(info_pub, camera_info(calibration.P_rect), node, 'camera_info received')
        deadline = time.monotonic() + 30
        while not received and time.monotonic() < deadline:
            detections_pub.publish(msg)
            time.sleep(0.2)
        assert received, node.output()
    out = received[-1]
    assert out.header.frame_id == 'base_link'
    assert out.pitch_source in (RangedObjectArray.PITCH_CALIBRATED,
                                RangedObjectArray.PITCH_ESTIMATED)
    assert abs(out.camera_pitch_rad) < 0.005 and out.camera_pitch_std_rad > 0
    for obj, near_x in zip(out.objects, (12.0, 25.0, 40.0)):
        assert obj.status == RangedObject.STATUS_OK
        assert obj.longitudinal_m == pytest.approx(near_x, rel=0.05)
        assert obj.cues_used & RangedObject.CUE_ROAD_CONTACT
        assert obj.cues_used & RangedObject.CUE_HEIGHT
        assert 0 < obj.longitudinal_std_m < 0.2 * near_x and obj.lateral_std_m > 0
    assert out.objects[0].longitudinal_std_m < out.objects[2].longitudinal_std_m
