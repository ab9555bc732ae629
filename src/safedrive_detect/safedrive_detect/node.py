# SPDX-License-Identifier: Apache-2.0
"""The safedrive-detect node: camera/image_raw -> detections (safedrive_msgs/Detection2DArray).

Thin wrapper around safedrive_detect.detector: parameters, message conversion, logging.
The image subscription is raw: the pixels are read as a view of the serialized bytes
(safedrive_common.image.image_from_cdr), not copied by rclpy's deserialization.
"""
import os
import re

from builtin_interfaces.msg import Time
import numpy as np
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.qos_overriding_options import QoSOverridingOptions
from safedrive_common.image import (array_to_image, CHANNELS, image_from_cdr, image_to_rgb,
                                    ImageFormatError)
from safedrive_common.node_main import NodeConfigurationError, run_node
from safedrive_common.params import declare, declare_all
from safedrive_common.qos import IMAGE_PUBLISHER_QOS, IMAGE_SUBSCRIBER_QOS, RESULT_QOS
from safedrive_common.stamps import stamp_to_ns
from safedrive_detect.detector import Detector, DetectorConfig
from safedrive_detect.stream import FrameGaps
from safedrive_msgs.msg import Detection2D, Detection2DArray
from sensor_msgs.msg import Image
from std_msgs.msg import Header

DEFAULTS = DetectorConfig()
PARAMETERS = (
    ('model_path', DEFAULTS.model_path,
     'ONNX model from safedrive-darknet2onnx; empty = bundled YOLOv4-tiny (COCO)'),
    ('names_path', DEFAULTS.names_path,
     'labels of the model, one a line; empty = the bundled coco.names'),
    ('class_map_path', DEFAULTS.class_map_path,
     'YAML model label -> KITTI class; empty = 1:1 for KITTI labels, else COCO map'),
    ('input_width', DEFAULTS.input_width, 'network input width [px], multiple of 32'),
    ('input_height', DEFAULTS.input_height, 'network input height [px], multiple of 32'),
    ('score_threshold', DEFAULTS.score_threshold,
     'minimum objectness * class probability of a detection, 0..1'),
    ('nms_threshold', DEFAULTS.nms_threshold,
     'IoU above which the weaker box of the same class is dropped, 0..1'),
    ('cross_class_nms_threshold', DEFAULTS.cross_class_nms_threshold,
     'IoU above which the weaker box of another class is dropped; 1.0 keeps both'),
    ('threads', DEFAULTS.threads, 'onnxruntime intra-op threads'),
    ('use_cuda', DEFAULTS.use_cuda, 'use the CUDA provider when onnxruntime has it'),
    ('precision', DEFAULTS.precision,
     "bundled model only: 'int8' (quantized, built into the cache) or 'fp32'"),
    ('band_height_px', DEFAULTS.band_height_px,
     'second pass over this many image rows around the horizon at native resolution; 0 = off'),
    ('band_centre_fraction', DEFAULTS.band_centre_fraction,
     'centre row of that band as a fraction of the image height, 0..1'),
    ('band_width_px', DEFAULTS.band_width_px,
     'width of that band in image columns, multiple of 32; 0 = the whole width'),
    ('band_centre_x_fraction', DEFAULTS.band_centre_x_fraction,
     'centre column of that band as a fraction of the image width, 0..1'),
)
# Warm-up frame before 'ready': KITTI's size (other sizes only re-allocate on frame one).
WARMUP_SIZE = (375, 1242)
WARMUP_RUNS = 3
DEBUG_COLOURS = {'Car': (0, 200, 255), 'Van': (0, 140, 255), 'Truck': (255, 120, 0),
                 'Tram': (200, 0, 200), 'Misc': (160, 160, 160), 'Pedestrian': (255, 40, 40),
                 'Cyclist': (40, 255, 40)}


def shared_memory_limit():
    """The shared-memory segment size of the Fast DDS profile in use, in words."""
    path = os.environ.get('FASTRTPS_DEFAULT_PROFILES_FILE', '')
    try:
        with open(path) as profile:
            found = re.search(r'<segment_size>\s*(\d+)\s*</segment_size>', profile.read())
    except OSError:
        found = None
    return f'{int(found.group(1)) / 2 ** 20:.0f} MiB in {path}' if found else \
        'the Fast DDS default (512 KiB)'


def to_message(detection):
    msg = Detection2D()
    msg.class_name = detection.class_name
    msg.model_label = detection.model_label
    msg.model_class_id = int(detection.model_class_id)
    msg.score = float(detection.score)
    msg.center_x = 0.5 * (detection.x1 + detection.x2)
    msg.center_y = 0.5 * (detection.y1 + detection.y2)
    msg.size_x = detection.x2 - detection.x1
    msg.size_y = detection.y2 - detection.y1
    return msg


def draw_detections(rgb, detections):
    """A copy of `rgb` with each box and its class drawn (for the debug topic)."""
    import cv2
    canvas = np.array(rgb, dtype=np.uint8, copy=True)
    for d in detections:
        colour = DEBUG_COLOURS.get(d.class_name, (255, 255, 255))
        corner1, corner2 = (int(d.x1), int(d.y1)), (int(d.x2), int(d.y2))
        cv2.rectangle(canvas, corner1, corner2, colour, 2)
        label_at = (corner1[0], max(corner1[1] - 4, 10))
        cv2.putText(canvas, f'{d.class_name} {d.score:.2f}', label_at,
                    cv2.FONT_HERSHEY_SIMPLEX, 0.45, colour, 1, cv2.LINE_AA)
    return canvas


class DetectNode(Node):
    def __init__(self):
        super().__init__('detect')
        values = declare_all(self, PARAMETERS)
        publish_debug = declare(self, 'publish_debug_image', False,
                                'also publish detections/image with the boxes drawn')
        try:
            self.detector = Detector(DetectorConfig(**values))
        except (ValueError, FileNotFoundError) as error:
            raise NodeConfigurationError(str(error)) from None
        # The first runs allocate and pick kernels (61-141 ms measured for the first frame):
        # do them now, so 'ready' means the first camera frame is served at full speed.
        warmup = np.full(WARMUP_SIZE + (3,), 127, np.uint8)
        for _ in range(WARMUP_RUNS):
            self.detector.detect(warmup)
        self.warned_encodings = set()
        self.publisher = self.create_publisher(Detection2DArray, 'detections', RESULT_QOS)
        self.debug_publisher = self.create_publisher(
            Image, 'detections/image', IMAGE_PUBLISHER_QOS) if publish_debug else None
        # Best-effort images that never arrive (one bigger than the transport carries, or
        # a congested link) would vanish without a trace: DDS reports them as lost
        # samples, and the node says so. (Frames its depth-1 queue replaces with a newer
        # one while it is busy are not lost: that is the newest-frame policy.)
        self.lost_images = 0
        self.gaps = FrameGaps()
        self.create_subscription(
            Image, 'camera/image_raw', self.on_image, IMAGE_SUBSCRIBER_QOS,
            event_callbacks=SubscriptionEventCallbacks(message_lost=self.on_images_lost),
            qos_overriding_options=QoSOverridingOptions.with_default_policies(), raw=True)
        config = self.detector.config
        self.get_logger().info(
            f'ready: model {self.detector.model_path}, input {config.input_width}x'
            f'{config.input_height}, band {config.band_height_px} rows x '
            f'{config.band_width_px or "all"} columns, '
            f'{config.threads} thread(s), providers {self.detector.session.get_providers()}, '
            f'warm-up {self.detector.last_timings_ms.get("inference", 0.0):.1f} ms inference, '
            f'debug image {"on" if publish_debug else "off"}')

    def on_images_lost(self, info):
        self.lost_images = int(info.total_count)
        self.get_logger().warning(
            f'{info.total_count_change} camera image(s) lost on the way here '
            f'({info.total_count} since start, as DDS reports it): an image larger than the '
            f'transport carries (Fast DDS shared-memory segment {shared_memory_limit()}) or '
            'a congested link',
            throttle_duration_sec=2.0)

    def on_image(self, data):
        try:
            msg = image_from_cdr(data)
        except ImageFormatError as error:
            self.get_logger().warning(f'rejected image: {error}', throttle_duration_sec=5.0)
            return
        header = Header(stamp=Time(sec=msg.stamp_sec, nanosec=msg.stamp_nanosec),
                        frame_id=msg.frame_id)
        missing = self.gaps.add(stamp_to_ns(header.stamp))
        if missing:
            period_ms = self.gaps.period_ns() / 1e6
            self.get_logger().warning(
                f'{missing} camera frame(s) missing before this one ({self.gaps.missing_total} '
                f'since start; image period {period_ms:.0f} ms): lost on the way (an image '
                f'larger than the transport carries, Fast DDS shared-memory segment '
                f'{shared_memory_limit()}) or skipped while this node was busy',
                throttle_duration_sec=2.0)
        try:
            rgb = image_to_rgb(msg)
        except ImageFormatError as error:
            if msg.encoding not in CHANNELS:
                if msg.encoding not in self.warned_encodings:
                    self.warned_encodings.add(msg.encoding)
                    self.get_logger().warning(f'skipping images with encoding '
                                              f'{msg.encoding!r}: {error}')
            else:
                self.get_logger().warning(f'rejected image: {error}', throttle_duration_sec=5.0)
            return
        try:
            detections = self.detector.detect(rgb)
        except Exception as error:  # one bad frame must not stop the node
            self.get_logger().error(f'detection failed on a frame: {error}',
                                    throttle_duration_sec=5.0)
            return
        out = Detection2DArray()
        out.header = header
        out.detections = [to_message(d) for d in detections]
        self.publisher.publish(out)
        if self.debug_publisher is not None:
            self.debug_publisher.publish(
                array_to_image(draw_detections(rgb, detections), 'rgb8', header))


def main(args=None):
    return run_node(DetectNode, args=args)
