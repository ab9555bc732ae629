# SPDX-License-Identifier: Apache-2.0
"""safedrive_common.image: Image CDR read without rclpy's copy, against rclpy's own
serialization (a KITTI-sized frame, every encoding, odd string lengths). The detect node's
tests run the same reading on real KITTI frames over DDS."""
import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from safedrive_common.image import (array_to_image, image_from_cdr, image_to_array,
                                    image_to_rgb, ImageFormatError)
from sensor_msgs.msg import Image


@pytest.fixture(scope='module')
def kitti_rgb():
    """1242x375 rgb8 with every byte position distinct mod 251 (a shifted read shows)."""
    return (np.arange(375 * 1242 * 3, dtype=np.int64) % 251).astype(np.uint8).reshape(
        375, 1242, 3)


@pytest.mark.parametrize('encoding, frame_id', [('rgb8', 'camera_optical_frame'),
                                                ('bgr8', 'c'), ('mono8', ''),
                                                ('rgb8', 'abcdefg')])
def test_cdr_read_gives_the_fields_and_pixels_rclpy_gives(kitti_rgb, encoding, frame_id):
    pixels = {'rgb8': kitti_rgb, 'bgr8': kitti_rgb[..., ::-1],
              'mono8': kitti_rgb[..., 1]}[encoding]
    msg = array_to_image(pixels, encoding)
    msg.header.frame_id = frame_id
    msg.header.stamp.sec, msg.header.stamp.nanosec = 1316995200, 103_500_000
    data = serialize_message(msg)
    ours, theirs = image_from_cdr(data), deserialize_message(data, Image)
    assert (ours.stamp_sec, ours.stamp_nanosec, ours.frame_id) == (
        theirs.header.stamp.sec, theirs.header.stamp.nanosec, theirs.header.frame_id)
    assert (ours.height, ours.width, ours.encoding, ours.step, ours.is_bigendian) == (
        theirs.height, theirs.width, theirs.encoding, theirs.step, theirs.is_bigendian)
    assert np.array_equal(image_to_array(ours), image_to_array(theirs))
    assert np.array_equal(image_to_rgb(ours), image_to_rgb(theirs))
    # A view of the bytes, not a copy.
    assert np.shares_memory(image_to_array(ours), np.frombuffer(data, np.uint8))


def test_a_padded_row_step_reads_like_rclpys():
    msg = array_to_image(np.arange(2 * 3 * 3, dtype=np.uint8).reshape(2, 3, 3), 'rgb8')
    msg.step = 12   # 3 bytes of padding per row
    msg.data = bytes(range(24))
    ours = image_from_cdr(serialize_message(msg))
    assert np.array_equal(image_to_array(ours), image_to_array(msg))


@pytest.mark.parametrize('cut, field', [(2, 'encapsulation'), (14, 'header.frame_id'),
                                        (50, 'encoding'), (66, 'data'), (-1, 'data')])
def test_truncated_bytes_are_an_error_naming_the_field(cut, field):
    msg = array_to_image(np.zeros((4, 5, 3), np.uint8), 'rgb8')
    msg.header.frame_id = 'camera_optical_frame'
    data = serialize_message(msg)
    with pytest.raises(ImageFormatError, match=field):
        image_from_cdr(data[:cut])


def test_an_unknown_encapsulation_is_refused():
    data = bytearray(serialize_message(array_to_image(np.zeros((2, 2), np.uint8), 'mono8')))
    data[1] = 7
    with pytest.raises(ImageFormatError, match='CDR encapsulation 0007'):
        image_from_cdr(bytes(data))
