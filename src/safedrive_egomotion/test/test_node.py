# SPDX-License-Identifier: Apache-2.0
"""safedrive-egomotion as a real process, talked to over real DDS (loopback only)."""
import math
import time

from geometry_msgs.msg import TwistStamped
import numpy as np
import pytest

from safedrive_common.image import array_to_image
from safedrive_common.qos import IMAGE_PUBLISHER_QOS, RESULT_QOS, STATE_PUBLISHER_QOS
from safedrive_common.testing import ManagedProcess, publish_until, RosPeer, venv_script
from safedrive_egomotion.synthetic import KITTI_K, road_pair, road_texture
from safedrive_msgs.msg import Detection2D, Detection2DArray, EgoMotion
from sensor_msgs.msg import CameraInfo, Image

NODE = venv_script('safedrive-egomotion')


@pytest.fixture
def ros_node():
    peer = RosPeer('egomotion_test')
    yield peer
    peer.close()


def camera_info(P, width=1242, height=375):
    msg = CameraInfo()
    msg.width, msg.height = width, height
    msg.p = [float(v) for v in np.asarray(P).ravel()]
    return msg


def image(pixels, frame):
    """Frame `frame` of a 10 Hz camera: stamp 5 s + frame * 0.1 s."""
    msg = array_to_image(np.repeat(pixels[..., None], 3, axis=2), 'rgb8')
    msg.header.stamp.sec, msg.header.stamp.nanosec = 5, frame * 100_000_000
    msg.header.frame_id = 'camera'
    return msg


def detections(frame):
    """Detections of frame `frame`: one small box in the sky (masks no road)."""
    msg = Detection2DArray()
    msg.header = image(np.zeros((2, 2), np.uint8), frame).header
    box = Detection2D()
    box.class_name = 'Car'
    box.center_x, box.center_y, box.size_x, box.size_y = 600.0, 40.0, 20.0, 10.0
    msg.detections = [box]
    return msg


def test_node_publishes_speed_only_when_valid(ros_node):
    node = ros_node.node
    motions, twists = [], []
    node.create_subscription(EgoMotion, 'egomotion', motions.append, RESULT_QOS)
    node.create_subscription(TwistStamped, 'vehicle/twist', twists.append, RESULT_QOS)
    image_pub = node.create_publisher(Image, 'camera/image_raw', IMAGE_PUBLISHER_QOS)
    detections_pub = node.create_publisher(Detection2DArray, 'detections', RESULT_QOS)
    info_pub = node.create_publisher(CameraInfo, 'camera/camera_info', STATE_PUBLISHER_QOS)
    older, newer = road_pair(0.9, texture=road_texture(seed=4), noise_std=2.0)
    flat = np.full_like(older, 128)
    P = np.hstack([KITTI_K, np.zeros((3, 1))])

    with ManagedProcess([NODE]) as process:
        process.wait_for_line('egomotion ready', timeout=60)
        ros_node.wait_connected([image_pub, info_pub, detections_pub],
                                ['egomotion', 'vehicle/twist'])
        publish_until(image_pub, image(older, 0), process, 'no valid camera/camera_info')
        publish_until(info_pub, camera_info(np.zeros((3, 4))), process, 'rejected camera_info')
        publish_until(info_pub, camera_info(P), process, 'camera_info received')

        def publish(frame, pixels, detections_of=None):
            count = len(motions)
            image_pub.publish(image(pixels, frame))
            if detections_of is not None:
                detections_pub.publish(detections(detections_of))
            ros_node.wait_until(lambda: len(motions) > count, f'egomotion for frame {frame}')

        # One frame at a time: the node's image queue is one deep.
        publish(1, older)                        # first frame: published at once
        detections_pub.publish(detections(1))
        time.sleep(0.3)
        publish(2, newer)                        # frame 1's detections are there
        image_pub.publish(image(flat, 3))        # frame 2's detections are not (yet):
        time.sleep(1.0)                          # frame 3 waits for them
        assert len(motions) == 2, [m.header.stamp.nanosec for m in motions]
        count = len(motions)
        detections_pub.publish(detections(2))
        ros_node.wait_until(lambda: len(motions) > count, 'egomotion once frame 2 is boxed')
        image_pub.publish(image(flat, 4))        # no detections for frame 3 ever:
        time.sleep(0.5)
        publish(5, flat)                         # frame 4 goes on with the nearest ones
        time.sleep(0.5)
        assert process.process.poll() is None, process.output()

    by_frame = {m.header.stamp.nanosec // 100_000_000: m for m in motions}
    assert not by_frame[1].valid and 'first frame' in by_frame[1].invalid_reason
    moving = by_frame[2]
    assert moving.valid and moving.header.frame_id == 'base_link', moving.invalid_reason
    assert moving.speed_mps == pytest.approx(9.0, rel=0.02)   # 0.9 m in 0.1 s
    assert moving.inliers > 50 and moving.speed_std_mps > 0
    assert sorted(by_frame) == [1, 2, 3, 4]     # frame 5 waits for frame 4's detections
    for frame in (3, 4):
        assert not by_frame[frame].valid and 'texture' in by_frame[frame].invalid_reason
        assert math.isnan(by_frame[frame].speed_mps)
    # A twist for the valid frame only, stamped with its image.
    assert [(t.header.stamp.sec, t.header.stamp.nanosec) for t in twists] == [(5, 200_000_000)]
    assert twists[0].twist.linear.x == pytest.approx(moving.speed_mps)
    assert twists[0].header.frame_id == 'base_link'
