# SPDX-License-Identifier: Apache-2.0
"""sensor_msgs/Image <-> numpy without cv_bridge.

Only the encodings the graph uses: rgb8, bgr8, mono8. Conversions check sizes and raise
ImageFormatError with a message that names what was wrong, so a node can log and go on.
"""
import array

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
