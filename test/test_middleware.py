# SPDX-License-Identifier: Apache-2.0
"""Every message type and a full-size camera image cross between processes over real DDS."""
from pathlib import Path
import sys
import time

import numpy as np
import pytest

from safedrive_common.image import image_to_array
from safedrive_common.qos import IMAGE_SUBSCRIBER_QOS, RESULT_QOS
from safedrive_common.testing import (filled_message, ManagedProcess, message_class,
                                      RosPeer, seeded_pixels)

PUBLISHER = Path(__file__).resolve().parent / 'tools' / 'middleware_publisher.py'
MSG_DIR = Path(__file__).resolve().parents[1] / 'src' / 'safedrive_msgs' / 'msg'
PROJECT_TYPES = sorted(f'safedrive_msgs/msg/{p.stem}' for p in MSG_DIR.glob('*.msg'))
# Standard types the graph exchanges besides its own.
STANDARD_TYPES = ['sensor_msgs/msg/CameraInfo', 'sensor_msgs/msg/CompressedImage',
                  'geometry_msgs/msg/TwistStamped', 'sensor_msgs/msg/NavSatFix',
                  'diagnostic_msgs/msg/DiagnosticArray']
COUNT = 5


@pytest.fixture
def ros_node():
    peer = RosPeer('middleware_test')
    yield peer.node
    peer.close()


def test_project_types_are_all_covered():
    assert len(PROJECT_TYPES) >= 11, PROJECT_TYPES


def test_every_message_type_crosses_processes(ros_node):
    types = PROJECT_TYPES + STANDARD_TYPES
    received = {t: [] for t in types}
    for type_name in types:
        ros_node.create_subscription(
            message_class(type_name), f'probe/{type_name.split("/")[-1]}',
            lambda msg, t=type_name: received[t].append(msg), RESULT_QOS)
    with ManagedProcess([sys.executable, PUBLISHER, 'messages', *types,
                         '--count', str(COUNT)]) as publisher:
        publisher.wait_for_line('published', timeout=90)
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline and any(len(v) < COUNT for v in received.values()):
            time.sleep(0.1)
    for type_name in types:
        expected = [filled_message(message_class(type_name), seed)
                    for seed in range(1, COUNT + 1)]
        got = received[type_name]
        assert got == expected, f'{type_name}: {len(got)} of {COUNT} received (or unequal)'


def test_full_size_image_stream_arrives_intact(ros_node):
    frames = []
    ros_node.create_subscription(message_class('sensor_msgs/msg/Image'), 'camera/image_raw',
                                 frames.append, IMAGE_SUBSCRIBER_QOS)
    with ManagedProcess([sys.executable, PUBLISHER, 'image', '--rate', '10',
                         '--duration', '5']) as publisher:
        publisher.wait_for_line('published', timeout=90)
        time.sleep(1.0)
    indices = [int(f.header.frame_id) for f in frames]
    assert indices == list(range(50)), f'received frames {indices}'
    for frame in frames:
        assert (frame.width, frame.height, frame.encoding) == (1242, 375, 'rgb8')
        np.testing.assert_array_equal(image_to_array(frame),
                                      seeded_pixels(int(frame.header.frame_id)))
