# SPDX-License-Identifier: Apache-2.0
"""safedrive-detect as its own process, fed real KITTI frames over real DDS (loopback)."""
import re
import subprocess
import time

import cv2
import numpy as np
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from safedrive_common.env import run_environment
from safedrive_common.image import array_to_image
from safedrive_common.kitti import read_raw_camera_calibration
from safedrive_common.qos import IMAGE_PUBLISHER_QOS, IMAGE_SUBSCRIBER_QOS, RESULT_QOS
from safedrive_common.stamps import ns_to_stamp, stamp_to_ns
from safedrive_common.testing import ManagedProcess, venv_script
from safedrive_msgs.msg import Detection2DArray
from sensor_msgs.msg import Image

WAIT_S = 60.0  # generous: seven engineers share two cores


class Feeder:
    """The test's side of the graph: publishes camera frames, collects what comes back."""

    def __init__(self):
        self.context = Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node('detect_test_feeder', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.images = self.node.create_publisher(Image, 'camera/image_raw',
                                                 IMAGE_PUBLISHER_QOS)
        self.results, self.debug_images = {}, {}
        self.node.create_subscription(
            Detection2DArray, 'detections',
            lambda m: self.results.setdefault(stamp_to_ns(m.header.stamp), m), RESULT_QOS)
        self.node.create_subscription(
            Image, 'detections/image',
            lambda m: self.debug_images.setdefault(stamp_to_ns(m.header.stamp), m),
            IMAGE_SUBSCRIBER_QOS)

    def spin_until(self, condition, timeout=WAIT_S):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if condition():
                return True
            self.executor.spin_once(timeout_sec=0.05)
        return condition()

    def send(self, msg, until, timeout=WAIT_S, resend_s=3.0):
        """Publish `msg` (again every resend_s: the node's input is best effort) until."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            self.images.publish(msg)
            if self.spin_until(until, min(resend_s, deadline - time.monotonic())):
                return True
        return False

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


def _frame(kitti_dir, index, stamp_ns, encoding='rgb8'):
    path = (kitti_dir / 'raw' / '2011_09_26' / '2011_09_26_drive_0052_sync' / 'image_02' /
            'data' / f'{index:010d}.png')
    bgr = cv2.imread(str(path), cv2.IMREAD_COLOR)
    pixels = {'rgb8': bgr[..., ::-1], 'bgr8': bgr,
              'mono8': cv2.cvtColor(bgr, cv2.COLOR_BGR2GRAY)}[encoding]
    msg = array_to_image(pixels, encoding)
    msg.header.frame_id = 'camera_optical'
    ns_to_stamp(stamp_ns, msg.header.stamp)
    return msg


@pytest.fixture(scope='module')
def detect_process():
    args = [venv_script('safedrive-detect'), '--ros-args', '-p', 'publish_debug_image:=true',
            '-p', 'threads:=1', '-p', 'score_threshold:=0.3']
    with ManagedProcess(args, name='detect') as process:
        process.wait_for_line('ready:', timeout=WAIT_S)
        yield process
    assert process.process.returncode == 0, process.output()


@pytest.fixture(scope='module')
def feeder(detect_process, kitti_dir):
    feeder = Feeder()
    feeder.kitti_dir = kitti_dir
    assert feeder.spin_until(lambda: feeder.images.get_subscription_count() > 0), \
        'detect node never subscribed to camera/image_raw'
    yield feeder
    feeder.close()


def test_real_kitti_frames_give_sensible_detections(feeder, detect_process, kitti_dir):
    principal_x = read_raw_camera_calibration(
        kitti_dir / 'raw' / '2011_09_26' / 'calib_cam_to_cam.txt').P_rect[0, 2]
    for index, encoding in ((0, 'rgb8'), (10, 'bgr8'), (20, 'mono8')):
        stamp = 1_317_000_000_000_000_000 + index * 103_500_000
        msg = _frame(kitti_dir, index, stamp, encoding)
        assert feeder.send(msg, lambda: stamp in feeder.results), detect_process.output()
        result = feeder.results[stamp]
        assert result.header.frame_id == 'camera_optical'
        cars = [d for d in result.detections if d.class_name == 'Car']
        print(index, encoding, [(d.class_name, d.model_label, round(d.score, 2),
                                 round(d.center_x), round(d.size_y)) for d in result.detections])
        # Dense traffic behind a lead car: it sits across the principal point's column.
        assert any(abs(d.center_x - principal_x) < d.size_x / 2 and d.size_y > 60
                   for d in cars), index
        for d in result.detections:
            assert d.score >= 0.3 and d.size_x > 0 and d.size_y > 0
            assert 0 <= d.center_x <= msg.width and 0 <= d.center_y <= msg.height
        assert feeder.spin_until(lambda: stamp in feeder.debug_images, 10.0)
        debug = feeder.debug_images[stamp]
        assert (debug.width, debug.height, debug.encoding) == (msg.width, msg.height, 'rgb8')


def test_bad_images_are_logged_and_skipped(feeder, detect_process, kitti_dir):
    stamp = 1_317_000_100_000_000_000
    odd = _frame(kitti_dir, 1, stamp)
    odd.encoding = '16UC1'
    for _ in range(3):
        feeder.images.publish(odd)
        feeder.spin_until(lambda: False, 0.3)
    detect_process.wait_for_line("encoding '16UC1'", timeout=WAIT_S)
    short = _frame(kitti_dir, 1, stamp + 1)
    short.data = short.data[:-10]
    assert feeder.send(short, lambda: 'rejected image' in detect_process.output())
    assert stamp not in feeder.results and stamp + 1 not in feeder.results
    # Still alive: a good frame after the bad ones is answered.
    good = _frame(kitti_dir, 2, stamp + 2)
    assert feeder.send(good, lambda: stamp + 2 in feeder.results), detect_process.output()
    assert sum("encoding '16UC1'" in line for line in detect_process.lines) == 1


def test_bad_parameter_exits_2_with_one_clear_line():
    done = subprocess.run(
        [venv_script('safedrive-detect'), '--ros-args', '-p', 'input_height:=100'],
        capture_output=True, text=True, timeout=120, env=run_environment())
    assert done.returncode == 2
    assert 'input_height=100: expected a positive multiple of 32' in done.stderr
    assert 'Traceback' not in done.stderr


def test_detections_are_empty_not_missing_on_a_blank_frame(feeder):
    stamp = 1_317_000_200_000_000_000
    msg = array_to_image(np.full((375, 1242, 3), 90, np.uint8), 'rgb8')
    ns_to_stamp(stamp, msg.header.stamp)
    assert feeder.send(msg, lambda: stamp in feeder.results)
    assert list(feeder.results[stamp].detections) == []


def test_images_too_big_for_the_transport_are_logged_not_lost_silently(feeder, detect_process):
    # 18 MB: more than the 16 MiB shared-memory segment of the shipped Fast DDS profile.
    # Each such frame must come back as detections or be counted in a "lost" log line.
    stamp, period = 1_317_000_300_000_000_000, 100_000_000
    for i in range(4):   # a steady 10 Hz stream first: the node learns the period
        assert feeder.send(_frame(feeder.kitti_dir, i, stamp + i * period),
                           lambda: stamp + i * period in feeder.results)
    big = array_to_image(np.full((1500, 4000, 3), 90, np.uint8), 'rgb8')
    big_stamps = [stamp + (4 + i) * period for i in range(4)]
    for big_stamp in big_stamps:
        ns_to_stamp(big_stamp, big.header.stamp)
        feeder.images.publish(big)
        feeder.spin_until(lambda: big_stamp in feeder.results, 4.0)
    after = stamp + 8 * period
    assert feeder.send(_frame(feeder.kitti_dir, 8, after), lambda: after in feeder.results)
    unanswered = sum(s not in feeder.results for s in big_stamps)
    print(f'{unanswered} of 4 big frames unanswered')
    if unanswered:
        detect_process.wait_for_line('missing before this one', timeout=WAIT_S)
    pattern = r'missing before this one \((\d+) since start'
    missing = [int(n) for n in re.findall(pattern, detect_process.output())]
    assert max(missing, default=0) >= unanswered
    if unanswered:
        assert '16 MiB in' in detect_process.output()   # names the limit it may have hit
