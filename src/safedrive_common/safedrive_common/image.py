# SPDX-License-Identifier: Apache-2.0
"""sensor_msgs/Image <-> numpy without cv_bridge.

Only the encodings the graph uses: rgb8, bgr8, mono8. Conversions check sizes and raise
ImageFormatError with a message that names what was wrong, so a node can log and go on.

image_from_cdr() reads a serialized sensor_msgs/Image (a raw subscription's bytes) with
the pixels as a view of those bytes: rclpy's own deserialization copies the 1.4 MB of a
KITTI frame into an array.array (about 1.7 ms a frame, measured).
"""
import array
from dataclasses import dataclass
import struct

import numpy as np

CHANNELS = {'rgb8': 3, 'bgr8': 3, 'mono8': 1}


class ImageFormatError(ValueError):
    """An Image message that cannot be read as the encoding it claims."""


def image_to_array(msg):
    """View of the pixels of `msg` as (H, W, 3) or (H, W) uint8, without copying.

    The result shares memory with msg.data: copy it before changing it.
    """
    channels = CHANNELS.get(msg.encoding)
    if channels is None:
        raise ImageFormatError(
            f'unsupported encoding {msg.encoding!r}; expected one of {sorted(CHANNELS)}')
    height, width, step = int(msg.height), int(msg.width), int(msg.step)
    if height <= 0 or width <= 0:
        raise ImageFormatError(f'empty image {width}x{height}')
    if step < width * channels:
        raise ImageFormatError(
            f'step {step} is smaller than width*channels = {width * channels}')
    data = msg.data
    size = len(data)
    if size != height * step:
        raise ImageFormatError(
            f'data has {size} bytes; expected height*step = {height}*{step} = {height * step}')
    buffer = np.frombuffer(data, dtype=np.uint8) if not isinstance(data, np.ndarray) \
        else data.view(np.uint8)
    rows = buffer.reshape(height, step)[:, :width * channels]
    return rows.reshape(height, width, channels) if channels > 1 else rows.reshape(height, width)


def image_to_rgb(msg):
    """Pixels of `msg` as (H, W, 3) RGB uint8 (a view where no conversion is needed)."""
    pixels = image_to_array(msg)
    if msg.encoding == 'bgr8':
        return pixels[..., ::-1]
    if msg.encoding == 'mono8':
        return np.repeat(pixels[..., None], 3, axis=2)
    return pixels


def array_to_image(pixels, encoding='rgb8', header=None, msg=None):
    """Fill a sensor_msgs/Image from a uint8 array ((H, W, 3) or (H, W) for mono8)."""
    if msg is None:
        from sensor_msgs.msg import Image
        msg = Image()
    pixels = np.ascontiguousarray(pixels, dtype=np.uint8)
    channels = CHANNELS.get(encoding)
    if channels is None:
        raise ImageFormatError(f'unsupported encoding {encoding!r}')
    expected_ndim = 3 if channels > 1 else 2
    if pixels.ndim != expected_ndim or (channels > 1 and pixels.shape[2] != channels):
        raise ImageFormatError(
            f'array of shape {pixels.shape} does not fit encoding {encoding}')
    if header is not None:
        msg.header = header
    msg.height, msg.width = int(pixels.shape[0]), int(pixels.shape[1])
    msg.encoding = encoding
    msg.is_bigendian = 0
    msg.step = msg.width * channels
    # An array.array skips the generated setter's per-byte range check (slow for 1.4 MB).
    msg.data = array.array('B', pixels.tobytes())
    return msg


@dataclass
class CdrImage:
    """The fields of a sensor_msgs/Image read from its CDR bytes; data is a uint8 view."""

    stamp_sec: int
    stamp_nanosec: int
    frame_id: str
    height: int
    width: int
    encoding: str
    is_bigendian: int
    step: int
    data: np.ndarray


class _CdrReader:
    """XCDR1 plain little- or big-endian reader (rmw_fastrtps' encoding of ROS messages)."""

    def __init__(self, data):
        self.data = memoryview(data)
        if len(self.data) < 4:
            raise ImageFormatError(f'serialized Image of {len(self.data)} bytes: expected a '
                                   '4-byte CDR encapsulation header and the fields')
        kind = bytes(self.data[:2])
        if kind not in (b'\x00\x00', b'\x00\x01'):
            raise ImageFormatError(f'CDR encapsulation {kind.hex()}: expected 0000 (big '
                                   'endian) or 0001 (little endian)')
        self.order = '<' if kind == b'\x00\x01' else '>'
        self.offset = 4   # alignment counts from after the encapsulation header

    def _take(self, size, what):
        end = self.offset + size
        if end > len(self.data):
            raise ImageFormatError(f'serialized Image ends at byte {len(self.data)} inside '
                                   f'{what} (needs {end})')
        start, self.offset = self.offset, end
        return start

    def uint32(self, what):
        self.offset += -(self.offset - 4) % 4
        start = self._take(4, what)
        return struct.unpack_from(self.order + 'I', self.data, start)[0]

    def int32(self, what):
        self.offset += -(self.offset - 4) % 4
        start = self._take(4, what)
        return struct.unpack_from(self.order + 'i', self.data, start)[0]

    def uint8(self, what):
        return self.data[self._take(1, what)]

    def string(self, what):
        length = self.uint32(what)          # includes the terminating NUL
        start = self._take(length, what)
        return bytes(self.data[start:start + max(length - 1, 0)]).decode('utf-8', 'replace')

    def octets(self, what):
        length = self.uint32(what)
        start = self._take(length, what)
        return np.frombuffer(self.data, dtype=np.uint8, count=length, offset=start)


def image_from_cdr(data):
    """CDR bytes of a sensor_msgs/Image -> CdrImage (pixels not copied; sizes checked by
    image_to_array as for a message)."""
    reader = _CdrReader(data)
    return CdrImage(
        stamp_sec=reader.int32('header.stamp.sec'),
        stamp_nanosec=reader.uint32('header.stamp.nanosec'),
        frame_id=reader.string('header.frame_id'), height=reader.uint32('height'),
        width=reader.uint32('width'), encoding=reader.string('encoding'),
        is_bigendian=reader.uint8('is_bigendian'), step=reader.uint32('step'),
        data=reader.octets('data'))
