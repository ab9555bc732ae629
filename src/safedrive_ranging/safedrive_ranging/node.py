# SPDX-License-Identifier: Apache-2.0
"""The safedrive-ranging node: detections + camera/camera_info -> ranged_objects.

Thin wrapper around safedrive_ranging.ranging and .pitch: parameters, message conversion,
logging. Detections that arrive before the first valid camera_info wait in a short bounded
queue and are ranged (in order, with their own stamps) once it arrives, so a late
camera_info match costs no frames.
"""
from collections import deque

import numpy as np
from rclpy.node import Node
from safedrive_common.log_once import LogOnce
from safedrive_common.node_main import NodeConfigurationError, run_node
from safedrive_common.params import declare_all
from safedrive_common.qos import RESULT_QOS, STATE_SUBSCRIBER_QOS
from safedrive_msgs.msg import Detection2DArray, RangedObject, RangedObjectArray
from safedrive_ranging.camera_model import CameraModel, CameraModelError
from safedrive_ranging.pitch import HorizonEstimator
from safedrive_ranging.ranging import STATUS_INVALID_BOX
from safedrive_ranging.settings import from_values, PARAMETERS
from sensor_msgs.msg import CameraInfo

PENDING_MAX = 30  # detections messages kept while waiting for camera_info (3 s at 10 Hz)


def detection_boxes(detections):
    """(N, 4) x1, y1, x2, y2 and the class names of Detection2D messages."""
    boxes = np.array([(d.center_x - d.size_x / 2, d.center_y - d.size_y / 2,
                       d.center_x + d.size_x / 2, d.center_y + d.size_y / 2)
                      for d in detections], float).reshape(-1, 4)
    return boxes, [d.class_name for d in detections]


def to_message(header, frame_id, detections, result, pitch):
    out = RangedObjectArray()
    out.header.stamp = header.stamp
    out.header.frame_id = frame_id
    out.camera_pitch_rad = float(pitch.pitch_rad)
    out.camera_pitch_std_rad = float(pitch.pitch_std_rad)
    out.pitch_source = int(pitch.source)
    for i, detection in enumerate(detections):
        obj = RangedObject()
        obj.detection = detection
        obj.status = int(result.status[i])
        obj.longitudinal_m = float(result.longitudinal_m[i])
        obj.lateral_m = float(result.lateral_m[i])
        obj.left_ground_point.x, obj.left_ground_point.y = map(float, result.left_ground_m[i])
        obj.right_ground_point.x, obj.right_ground_point.y = \
            map(float, result.right_ground_m[i])
        obj.longitudinal_std_m = float(result.longitudinal_std_m[i])
        obj.lateral_std_m = float(result.lateral_std_m[i])
        obj.width_m = float(result.width_m[i])
        obj.cues_used = int(result.cues_used[i])
        out.objects.append(obj)
    return out


class RangingNode(Node):
    def __init__(self):
        super().__init__('ranging')
        values = declare_all(self, PARAMETERS)
        try:
            self.mount, self.config = from_values(values)
        except ValueError as error:
            raise NodeConfigurationError(f'bad parameter: {error}') from None
        self.frame_id = values['frame_id']
        self.horizon = HorizonEstimator(self.config, values['pitch_correlation_s'],
                                        enabled=values['estimate_pitch'])
        self.camera = None
        self._camera_key = None
        self._log_once = LogOnce(self.get_logger())
        self._pending = deque(maxlen=PENDING_MAX)
        self.publisher = self.create_publisher(RangedObjectArray, 'ranged_objects', RESULT_QOS)
        self.create_subscription(CameraInfo, 'camera/camera_info', self.on_camera_info,
                                 STATE_SUBSCRIBER_QOS)
        self.create_subscription(Detection2DArray, 'detections', self.on_detections,
                                 RESULT_QOS)
        self.get_logger().info(
            f'ranging ready: method={self.config.method}, camera '
            f'{self.mount.camera_height_m} m above the road, '
            f'{self.mount.camera_to_bumper_m} m behind the bumper, pitch '
            f'{"estimated per frame" if values["estimate_pitch"] else "calibrated"}, '
            f'frame_id {self.frame_id}')

    def on_camera_info(self, msg):
        key = (tuple(msg.p), msg.width, msg.height)
        if key == self._camera_key:
            return
        try:
            if not (msg.width > 0 and msg.height > 0):
                raise CameraModelError(
                    f'image size {msg.width}x{msg.height}; expected the width and height of '
                    'the calibrated image (> 0)')
            camera = CameraModel(np.array(msg.p, float), self.mount, (msg.width, msg.height))
        except CameraModelError as error:
            self._log_once(('bad P', key), f'rejected camera_info: {error}; '
                           + ('keeping the previous calibration' if self.camera else
                              'ranged_objects stays silent until a valid one arrives'),
                           level='error')
            return
        if self.camera is None:
            self.get_logger().info(f'camera_info received: P fx={camera.K[0, 0]:.1f} '
                                   f'cy={camera.K[1, 2]:.1f}, image {msg.width}x{msg.height}')
        self.camera, self._camera_key = camera, key
        self.horizon.reset()
        if self._pending:
            self.get_logger().info(f'ranging {len(self._pending)} detections messages that '
                                   'arrived before the camera_info')
        while self._pending:
            self._range(self._pending.popleft())

    def on_detections(self, msg):
        if self.camera is None:
            self._log_once('no camera', 'no valid camera/camera_info yet: keeping the last '
                           f'{PENDING_MAX} detections messages to range once one arrives')
            self._pending.append(msg)
            return
        self._range(msg)

    def _range(self, msg):
        try:
            boxes, classes = detection_boxes(msg.detections)
            stamp_s = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
            result, pitch = self.horizon.range_frame(self.camera, boxes, classes, stamp_s)
            for name in result.unknown_classes:
                self._log_once(('class', name), f'unknown class {name!r}: ranged with a '
                               'generic size prior and a wide sigma (warned once per class)')
            if (result.status == STATUS_INVALID_BOX).any():
                for reason in result.invalid_reasons:
                    self._log_once(('invalid', reason), f'invalid detection box ({reason}): '
                                   'STATUS_INVALID_BOX, no distance (logged once per kind)')
            out = to_message(msg.header, self.frame_id, msg.detections, result, pitch)
        except Exception as error:  # one bad message must not stop the node
            self._log_once(('ranging', type(error).__name__),
                           f'cannot range a detections message ({type(error).__name__}: '
                           f'{error}); skipping it (logged once per kind)', level='error')
            return
        self.publisher.publish(out)


def main(args=None):
    return run_node(RangingNode, args=args)


if __name__ == '__main__':
    raise SystemExit(main())
