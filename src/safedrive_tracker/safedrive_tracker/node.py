# SPDX-License-Identifier: Apache-2.0
"""safedrive-tracker: ranged_objects (+ vehicle/twist) -> tracks, every frame.

Thin ROS layer over safedrive_tracker.core: parameters, message conversion, ego speed.
The ego speed of a frame is the latest vehicle/twist whose stamp lies within
`max_ego_speed_age_s` of the frame's stamp (data clock, so bag replays work); without one
(or with an implausible one, see the core) the tracks carry no absolute velocity. The
camera's field of view comes from camera/camera_info (P, width) and the camera's place on
the vehicle (parameters, as ranging's). Tracks are in 'base_link' (the frame_id
parameter) with the stamp of the image they came from.
"""
from dataclasses import fields
import math

from geometry_msgs.msg import TwistStamped
from rclpy.node import Node
from safedrive_common.field_of_view import FieldOfView
from safedrive_common.kitti import CAMERA_TO_BUMPER_M
from safedrive_common.log_once import LogOnce
from safedrive_common.node_main import NodeConfigurationError, run_node
from safedrive_common.params import declare_all
from safedrive_common.qos import RESULT_QOS, STATE_SUBSCRIBER_QOS
from safedrive_common.scenarios import Measurement
from safedrive_common.stamps import stamp_to_sec
from safedrive_msgs.msg import RangedObject, RangedObjectArray, Track, TrackArray
from safedrive_tracker.core import make_tracker, TrackerConfig
from sensor_msgs.msg import CameraInfo

DESCRIPTIONS = {
    'method': "association method: 'kalman' (default) or 'euclidean' (the paper's)",
    'max_missed_frames': 'euclidean: purge after this many missed frames (stamps); 0 = 3 '
                         '(the paper)',
    'max_time_gap_s': 'a stamp gap longer than this resets the tracker [s]',
    'reported_std_scale': "ranging's own sigmas are multiplied by this",
    'longitudinal_std_per_m2': 'range noise model where ranging gives no sigma: road-plane '
                               'term k * d^2 [1/m] (0.001: 1% at 10 m, 5% at 50 m)',
    'longitudinal_std_fraction': 'range noise model: box jitter term f * d, combined as '
                                 'hypot(k d^2, f d) [1] (0.025 measured on KITTI 0052)',
    'longitudinal_std_min_m': 'lower bound of the modelled longitudinal noise [m] (0.3: '
                              'box jitter of near objects measured on KITTI 0052)',
    'lateral_std_near_m': 'modelled lateral measurement noise at 10 m and nearer [m]',
    'lateral_std_far_m': 'modelled lateral measurement noise at 50 m and farther [m]',
    'euclidean_longitudinal_gate_m': 'euclidean: longitudinal matching threshold [m] (paper 6)',
    'euclidean_lateral_gate_m': 'euclidean: lateral matching threshold [m] (paper 1)',
    'confirmation_updates': 'kalman: updates at distinct stamps before a track is confirmed',
    'confirmation_time_s': 'kalman: ... spanning at least this time [s]',
    'max_coast_s': 'kalman: a confirmed track not updated for longer is deleted [s]',
    'tentative_max_coast_s': 'kalman: a tentative track not updated for longer is deleted [s]',
    'max_range_m': 'kalman: tracks predicted beyond this longitudinal distance are deleted '
                   "[m] (= ranging's max_range_m)",
    'gate_chi2': 'kalman: Mahalanobis gate, chi-square 2 dof (13.82 = 99.9%)',
    'second_chance_gate_chi2': 'kalman: wider gate for confirmed tracks left without a '
                               'detection, on leftover detections (40 = 6.3 sigma)',
    'face_change_cost': 'kalman: association cost of a change of the visible face',
    'acceleration_std_longitudinal_mps2': 'kalman: process noise, relative acceleration '
                                          'along x [m/s^2]',
    'acceleration_std_lateral_mps2': 'kalman: process noise, relative acceleration along y '
                                     '[m/s^2]',
    'yaw_acceleration_std_radps2': 'kalman: process noise, ego yaw acceleration (moves an '
                                   'object at range r by r * alpha) [rad/s^2]',
    'initial_velocity_std_longitudinal_mps': 'kalman: velocity uncertainty of a new track, x '
                                             '[m/s]',
    'initial_velocity_std_lateral_mps': 'kalman: velocity uncertainty of a new track, y [m/s]',
    'consistency_window_updates': 'kalman: reported velocity std is scaled by sqrt(mean NIS '
                                  '/ dof) of this many latest updates when above 1; 0 = off',
    'max_ego_speed_mps': 'an ego speed not finite or above this is not used (no absolute '
                         'velocities) [m/s] (70 = 252 km/h)',
    'max_objects_per_message': 'at most this many usable objects per message are tracked '
                               '(the nearest); more are dropped with a log line',
    'duplicate_width_fraction': 'two detections of one class nearer than this share of the '
                                'class width are one object; 0 = off',
}
NODE_PARAMETERS = (
    ('max_ego_speed_age_s', 0.5,
     'a vehicle/twist stamped farther than this from the frame is not used [s]'),
    ('frame_id', 'base_link', 'header.frame_id of the tracks (the vehicle frame)'),
    ('use_camera_info', True,
     'kalman: delete unmatched tracks outside the field of view of camera/camera_info'),
    ('camera_to_bumper_m', CAMERA_TO_BUMPER_M,
     "camera optical centre behind the front bumper [m] (= ranging's; KITTI 1.65)"),
    ('camera_lateral_offset_m', 0.0,
     "camera optical centre left of the vehicle centre line [m] (= ranging's)"),
)


def _sigma(value):
    """A message's 0 (never set) or non-finite sigma is unknown (NaN)."""
    value = float(value)
    return value if math.isfinite(value) and value > 0.0 else math.nan


def to_measurement(ranged):
    return Measurement(class_name=ranged.detection.class_name,
                       longitudinal_m=float(ranged.longitudinal_m),
                       lateral_m=float(ranged.lateral_m), status=int(ranged.status),
                       longitudinal_std_m=_sigma(ranged.longitudinal_std_m),
                       lateral_std_m=_sigma(ranged.lateral_std_m),
                       width_m=_sigma(ranged.width_m), source=ranged)


def to_track(estimate):
    source = estimate.last_measurement.source
    return Track(
        id=int(estimate.id), class_name=estimate.class_name, state=int(estimate.state),
        longitudinal_m=estimate.longitudinal_m, lateral_m=estimate.lateral_m,
        velocity_longitudinal_mps=estimate.velocity_longitudinal_mps,
        velocity_lateral_mps=estimate.velocity_lateral_mps,
        position_std_m=estimate.position_std_m,
        velocity_longitudinal_std_mps=estimate.velocity_longitudinal_std_mps,
        velocity_lateral_std_mps=estimate.velocity_lateral_std_mps,
        absolute_velocity_valid=bool(estimate.absolute_velocity_valid),
        absolute_velocity_longitudinal_mps=estimate.absolute_velocity_longitudinal_mps,
        absolute_velocity_lateral_mps=estimate.absolute_velocity_lateral_mps,
        age_frames=int(estimate.age_frames), missed_frames=int(estimate.missed_frames),
        last_measurement=source if isinstance(source, RangedObject) else RangedObject(),
        longitudinal_std_m=float(estimate.longitudinal_std_m),
        lateral_std_m=float(estimate.lateral_std_m),
        covariance=[float(v) for v in estimate.covariance],
        length_m=float(estimate.length_m), width_m=float(estimate.width_m))


class TrackerNode(Node):

    def __init__(self):
        super().__init__('tracker')
        self.tracker = make_tracker(self._declare_config(), log=self.get_logger().warning)
        values = declare_all(self, NODE_PARAMETERS)
        self.max_ego_age_s = values['max_ego_speed_age_s']
        if not self.max_ego_age_s > 0.0:
            raise NodeConfigurationError(
                f'parameter max_ego_speed_age_s={self.max_ego_age_s!r}: expected a time > 0 s')
        self.frame_id = values['frame_id']
        if not self.frame_id:
            raise NodeConfigurationError('parameter frame_id is empty: expected a frame name')
        self.camera_xy_m = (-values['camera_to_bumper_m'], values['camera_lateral_offset_m'])
        self.camera_key = None       # (P, width) of the camera_info the view comes from
        self.ego = None              # (stamp_s, speed_mps) of the latest twist
        self._log_problem = LogOnce(self.get_logger(), level='error',
                                    suffix=' (logged once per kind of problem)')
        self.publisher = self.create_publisher(TrackArray, 'tracks', RESULT_QOS)
        self.create_subscription(RangedObjectArray, 'ranged_objects', self.on_ranged_objects,
                                 RESULT_QOS)
        self.create_subscription(TwistStamped, 'vehicle/twist', self.on_twist,
                                 STATE_SUBSCRIBER_QOS)
        use_view = values['use_camera_info'] and hasattr(self.tracker, 'set_field_of_view')
        if use_view:
            self.create_subscription(CameraInfo, 'camera/camera_info', self.on_camera_info,
                                     STATE_SUBSCRIBER_QOS)
        config = self.tracker.config
        self.get_logger().info(
            f'ready: method {config.method}, frame {self.frame_id}, field of view from '
            f'camera_info {"on" if use_view else "off"}, max ego speed age '
            f'{self.max_ego_age_s} s')

    def _declare_config(self):
        defaults = TrackerConfig()
        values = declare_all(self, [(item.name, getattr(defaults, item.name),
                                     DESCRIPTIONS[item.name]) for item in fields(TrackerConfig)])
        try:
            return TrackerConfig(**values).validate()
        except ValueError as error:
            raise NodeConfigurationError(f'parameter {error}') from None

    def on_camera_info(self, msg):
        key = (tuple(msg.p), int(msg.width))
        if key == self.camera_key:
            return
        try:
            view = FieldOfView.from_projection(msg.p, msg.width, self.camera_xy_m,
                                               self.tracker.config.max_range_m)
        except ValueError as error:
            self._log_problem('camera_info', f'camera_info not used for the field of view: '
                              f'{error}')
            return
        self.camera_key = key
        self.tracker.set_field_of_view(view)
        self.get_logger().info(
            f'field of view from camera_info: bearings {math.degrees(view.left_bearing_rad):.1f}'
            f' to {math.degrees(view.right_bearing_rad):.1f} deg')

    def on_twist(self, msg):
        self.ego = (stamp_to_sec(msg.header.stamp), float(msg.twist.linear.x))

    def ego_speed_at(self, stamp_s):
        if self.ego is None or abs(stamp_s - self.ego[0]) > self.max_ego_age_s:
            return None
        return self.ego[1]

    def on_ranged_objects(self, msg):
        try:
            stamp_s = stamp_to_sec(msg.header.stamp)
            estimates = self.tracker.update(stamp_s, [to_measurement(o) for o in msg.objects],
                                            self.ego_speed_at(stamp_s))
            out = TrackArray(header=msg.header, tracks=[to_track(e) for e in estimates])
            out.header.frame_id = self.frame_id
        except Exception as error:     # one bad message must not stop the node
            self._log_problem(type(error).__name__, f'frame skipped: {error!r}')
            return
        self.publisher.publish(out)


def main(args=None):
    return run_node(TrackerNode, args=args)


if __name__ == '__main__':
    raise SystemExit(main())
