# SPDX-License-Identifier: Apache-2.0
"""Publisher process for test_middleware.py.

messages TYPE...: publishes filled_message(TYPE, seed) for seeds 1..COUNT on topic
    `probe/<Name>` once a subscriber has matched.
image: publishes 1242x375 rgb8 frames at RATE Hz for DURATION s on `camera/image_raw`,
    frame i filled from a seeded generator so the receiver can check every pixel.
"""
import argparse
import sys
import time

import rclpy

from safedrive_common.env import configure_process_environment
from safedrive_common.image import array_to_image
from safedrive_common.qos import IMAGE_PUBLISHER_QOS, RESULT_QOS
from safedrive_common.testing import filled_message, message_class, seeded_pixels


def wait_for_match(node, publishers, timeout_s=30.0):
    deadline = time.monotonic() + timeout_s
    while any(p.get_subscription_count() == 0 for p in publishers):
        if time.monotonic() > deadline:
            sys.exit('no subscriber matched within %.0f s' % timeout_s)
        rclpy.spin_once(node, timeout_sec=0.05)
    time.sleep(0.5)  # let the reader side finish matching too


def publish_messages(node, types, count):
    publishers = [(t, node.create_publisher(message_class(t), f'probe/{t.split("/")[-1]}',
                                            RESULT_QOS)) for t in types]
    wait_for_match(node, [p for _, p in publishers])
    for seed in range(1, count + 1):
        for type_name, publisher in publishers:
            publisher.publish(filled_message(message_class(type_name), seed))
        time.sleep(0.02)
    print('published', count * len(types), flush=True)


def publish_images(node, rate_hz, duration_s):
    publisher = node.create_publisher(
        message_class('sensor_msgs/msg/Image'), 'camera/image_raw', IMAGE_PUBLISHER_QOS)
    wait_for_match(node, [publisher])
    frames = int(round(rate_hz * duration_s))
    start = time.monotonic()
    for index in range(frames):
        msg = array_to_image(seeded_pixels(index), 'rgb8')
        msg.header.frame_id = str(index)
        msg.header.stamp = node.get_clock().now().to_msg()
        time.sleep(max(0.0, start + index / rate_hz - time.monotonic()))
        publisher.publish(msg)
    print('published', frames, flush=True)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument('mode', choices=['messages', 'image'])
    parser.add_argument('types', nargs='*')
    parser.add_argument('--count', type=int, default=5)
    parser.add_argument('--rate', type=float, default=10.0)
    parser.add_argument('--duration', type=float, default=5.0)
    args = parser.parse_args()
    configure_process_environment()
    rclpy.init()
    node = rclpy.create_node('middleware_publisher')
    if args.mode == 'messages':
        publish_messages(node, args.types, args.count)
    else:
        publish_images(node, args.rate, args.duration)
    time.sleep(1.0)  # keep the writer alive until reliable delivery completes
    node.destroy_node()
    rclpy.shutdown()


if __name__ == '__main__':
    main()
