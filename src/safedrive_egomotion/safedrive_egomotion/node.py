# SPDX-License-Identifier: Apache-2.0
"""The safedrive-egomotion node: camera/image_raw + camera_info -> vehicle/twist, egomotion.

Thin wrapper around safedrive_egomotion.egomotion: parameters, message conversion,
logging. With detections on, an image waits (at most until the next image) for the
detections of the image before it, whose moving road users are masked out of the road.
A valid estimate is published on both topics; an invalid one only on egomotion
(valid=false, the reason, speed NaN) and never as a twist: the danger node then knows it
has no ego speed instead of reading a made-up one.
"""
from collections import deque

from geometry_msgs.msg import TwistStamped
import numpy as np
from rclpy.node import Node
from rclpy.qos_overriding_options import QoSOverridingOptions
from safedrive_common.image import image_to_array, ImageFormatError
from safedrive_common.log_once import LogOnce
from safedrive_common.node_main import NodeConfigurationError, run_node
from safedrive_common.params import declare_all
from safedrive_common.qos import (IMAGE_SUBSCRIBER_QOS, RESULT_QOS, STATE_PUBLISHER_QOS,
                                  STATE_SUBSCRIBER_QOS)
from safedrive_common.stamps import stamp_to_ns
from safedrive_egomotion.egomotion import camera_matrix, EgoMotionEstimator
from safedrive_egomotion.settings import from_values, PARAMETERS
from safedrive_msgs.msg import Detection2DArray, EgoMotion
from sensor_msgs.msg import CameraInfo, Image

DETECTIONS_KEPT = 8   # recent detection arrays kept to find the older image's own


def detection_boxes(msg):
    """(N, 4) x1, y1, x2, y2 [px] of a Detection2DArray."""
    return np.array([(d.center_x - d.size_x / 2, d.center_y - d.size_y / 2,
                      d.center_x + d.size_x / 2, d.center_y + d.size_y / 2)
                     for d in msg.detections], float).reshape(-1, 4)


def to_messages(header, estimate, frame_id):
    """(EgoMotion, TwistStamped or None) of one estimate; header: the newer image's."""
    out = EgoMotion()
    out.header.stamp = header.stamp
    out.header.frame_id = frame_id
    out.valid = bool(estimate.valid)
    out.invalid_reason = '' if estimate.valid else estimate.reason
    out.standstill = bool(estimate.standstill)
    out.speed_mps = float(estimate.speed_mps)
    out.speed_std_mps = float(estimate.speed_std_mps)
    out.yaw_rate_radps = float(estimate.yaw_rate_radps)
    out.yaw_rate_std_radps = float(estimate.yaw_rate_std_radps)
    out.camera_pitch_rad = float(estimate.pitch_rad)
    out.camera_pitch_std_rad = float(estimate.pitch_std_rad)
    out.inliers = int(estimate.inliers)
    if not estimate.valid:
        return out, None
    twist = TwistStamped()
    twist.header = out.header
    twist.twist.linear.x = float(estimate.speed_mps)
    twist.twist.angular.z = float(estimate.yaw_rate_radps)
    return out, twist


class EgoMotionNode(Node):
    def __init__(self):
        super().__init__('egomotion')
        values = declare_all(self, PARAMETERS)
        try:
            self.config, self.settings = from_values(values)
        except ValueError as error:
            raise NodeConfigurationError(f'bad parameter: {error}') from None
        self.estimator = None
        self._camera_key = None
        self._previous_stamp_ns = None
        self._detections = deque(maxlen=DETECTIONS_KEPT)   # (stamp ns, boxes)
        self._pending = None    # an image waiting for the older image's detections
        self._log_once = LogOnce(self.get_logger())
        self._valid_before = None
        self.egomotion_publisher = self.create_publisher(EgoMotion, 'egomotion', RESULT_QOS)
        self.twist_publisher = self.create_publisher(TwistStamped, 'vehicle/twist',
                                                     STATE_PUBLISHER_QOS)
        self.create_subscription(CameraInfo, 'camera/camera_info', self.on_camera_info,
                                 STATE_SUBSCRIBER_QOS)
        # qos_overrides./<topic>.subscription.{reliability,depth,...}:=... (read-only)
        self.create_subscription(Image, 'camera/image_raw', self.on_image,
                                 IMAGE_SUBSCRIBER_QOS,
                                 qos_overriding_options=QoSOverridingOptions
                                 .with_default_policies())
        if self.settings.use_detections:
            self.create_subscription(Detection2DArray, 'detections', self.on_detections,
                                     RESULT_QOS)
        self.get_logger().info(
            f'egomotion ready: camera {self.config.camera_height_m} m above the road, '
            f'pitch prior {self.config.camera_pitch_rad} rad, image halved '
            f'{self.config.downscale_levels}x, detections '
            f'{"masked" if self.settings.use_detections else "not used"}')

    def on_camera_info(self, msg):
        key = (tuple(msg.p), msg.width, msg.height)
        if key == self._camera_key:
            return
        try:
            K = camera_matrix(np.array(msg.p, float).reshape(3, 4))
            if not (msg.width > 0 and msg.height > 0):
                raise ValueError(f'image size {msg.width}x{msg.height}; expected > 0')
            estimator = EgoMotionEstimator(K, (msg.width, msg.height), self.config)
        except ValueError as error:
            self._log_once(('bad camera_info', key), f'rejected camera_info: {error}; '
                           + ('keeping the previous calibration' if self.estimator else
                              'egomotion stays silent until a valid one arrives'),
                           level='error')
            return
        if self.estimator is None:
            self.get_logger().info(f'camera_info received: fx={K[0, 0]:.1f} cy={K[1, 2]:.1f}'
                                   f', image {msg.width}x{msg.height}')
        self.estimator, self._camera_key = estimator, key

    def on_detections(self, msg):
        try:
            stamp_ns = stamp_to_ns(msg.header.stamp)
            self._detections.append((stamp_ns, detection_boxes(msg)))
        except Exception as error:  # one bad message must not stop the node
            self._log_once(('detections', type(error).__name__),
                           f'ignoring a detections message ({type(error).__name__}: {error})')
            return
        if self._pending is not None and stamp_ns == self._previous_stamp_ns:
            pending, self._pending = self._pending, None
            self._process(pending)

    def _boxes_for(self, stamp_ns, exact=False):
        """Boxes of the detections of the image at `stamp_ns` (else the nearest recent)."""
        if stamp_ns is None or not self._detections:
            return None
        stamp, boxes = min(self._detections, key=lambda item: abs(item[0] - stamp_ns))
        if stamp == stamp_ns:
            return boxes
        if exact or abs(stamp - stamp_ns) * 1e-9 > self.settings.detections_max_age_s:
            return None
        return boxes

    def on_image(self, msg):
        if self.estimator is None:
            self._log_once('no camera', 'no valid camera/camera_info yet: not publishing '
                           'egomotion until one arrives')
            return
        if self._pending is not None:
            # The older image's detections did not come before the next image (the
            # detector dropped it): go on with the nearest ones.
            pending, self._pending = self._pending, None
            self._process(pending)
        if self.settings.use_detections and self._previous_stamp_ns is not None \
                and self._boxes_for(self._previous_stamp_ns, exact=True) is None:
            # Wait for the older image's own detections: boxes of another frame miss
            # the moving road users they are meant to mask.
            self._pending = msg
            return
        self._process(msg)

    def _process(self, msg):
        stamp_ns = stamp_to_ns(msg.header.stamp)
        try:
            pixels = image_to_array(msg)
            if msg.encoding == 'bgr8':
                pixels = pixels[..., ::-1]
            boxes = self._boxes_for(self._previous_stamp_ns) \
                if self.settings.use_detections else None
            estimate = self.estimator.update(pixels, stamp_ns * 1e-9, boxes)
        except (ImageFormatError, ValueError) as error:
            self._log_once(('image', str(error)[:40]), f'cannot use an image '
                           f'({error}); skipping it (logged once per kind)', level='error')
            return
        except Exception as error:  # one bad message must not stop the node
            self._log_once(('estimate', type(error).__name__),
                           f'ego-motion estimate failed ({type(error).__name__}: {error}); '
                           'skipping the image (logged once per kind)', level='error')
            return
        self._previous_stamp_ns = stamp_ns
        egomotion, twist = to_messages(msg.header, estimate, self.settings.frame_id)
        self.egomotion_publisher.publish(egomotion)
        if twist is not None:
            self.twist_publisher.publish(twist)
        self._log_validity(estimate)

    def _log_validity(self, estimate):
        if estimate.valid == self._valid_before or estimate.reason.startswith('first frame'):
            return
        self._valid_before = estimate.valid
        if estimate.valid:
            self.get_logger().info(f'ego motion valid: {estimate.speed_mps:.2f} m/s, '
                                   f'{estimate.inliers} road features')
        else:
            self.get_logger().warning(f'ego motion invalid (no twist published): '
                                      f'{estimate.reason}')


def main(args=None):
    import cv2
    cv2.setNumThreads(1)   # the graph shares few cores; OpenCV's pool would compete
    return run_node(EgoMotionNode, args=args)


if __name__ == '__main__':
    raise SystemExit(main())
