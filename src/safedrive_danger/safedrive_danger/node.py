# SPDX-License-Identifier: Apache-2.0
"""safedrive-danger: tracks + vehicle/twist -> danger (safedrive_msgs/Danger), every frame.

Thin ROS layer over safedrive_danger.core: parameters, message conversion, input freshness
(ego speed against the tracks on the data clock, see freshness.py; tracks against the node
clock, which follows /clock with use_sim_time) and the tracks watchdog. Without a usable
ego speed the frame is still evaluated (ego_speed_valid false, skipped_criteria say what
was left out); stale tracks make it invalid.
"""
from geometry_msgs.msg import TwistStamped
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from safedrive_common.node_main import NodeConfigurationError, run_node
from safedrive_common.params import declare, declare_all
from safedrive_common.qos import DANGER_QOS, RESULT_QOS, STATE_SUBSCRIBER_QOS
from safedrive_common.stamps import ns_to_stamp, stamp_to_ns, stamp_to_sec
from safedrive_danger.common import from_track
from safedrive_danger.config import DangerConfig, NODE_PARAMETERS, parameter_fields
from safedrive_danger.core import DangerEvaluator
from safedrive_danger.freshness import EgoSpeedBuffer
from safedrive_msgs.msg import Danger, DangerObject, TrackArray
from std_msgs.msg import Header


def to_danger_object(result):
    return DangerObject(
        track_id=int(result.track_id), class_name=result.class_name, zone=int(result.zone),
        criterion=int(result.criterion), danger=float(result.danger),
        haptic_level=int(result.haptic_level), longitudinal_m=float(result.longitudinal_m),
        lateral_m=float(result.lateral_m), ttc_s=float(result.ttc_s),
        in_path=bool(result.in_path), lateral_clearance_m=float(result.lateral_clearance_m),
        closing_speed_mps=float(result.closing_speed_mps),
        closing_speed_std_mps=float(result.closing_speed_std_mps),
        acceleration_longitudinal_mps2=float(result.acceleration_longitudinal_mps2),
        time_to_impact_s=float(result.time_to_impact_s))


def clock_problem(lag_s, max_delay_s, mode, replay_offset_s):
    """(reason the tracks are stale or '', note for skipped_criteria or '').

    `lag_s`: node clock minus tracks stamp.
    """
    if mode == 'off':
        return '', ''
    if mode == 'auto' and abs(lag_s) > replay_offset_s:
        return '', (f'node_clock_freshness: tracks stamped {lag_s / 86400.0:.1f} days from '
                    'the node clock (a replay without use_sim_time?); judged between the '
                    'inputs only')
    if lag_s > max_delay_s:
        return (f'tracks are {lag_s:.3f} s older than the node clock (max_tracks_delay_s = '
                f'{max_delay_s} s)'), ''
    if -lag_s > max_delay_s:
        return (f'tracks are stamped {-lag_s:.3f} s ahead of the node clock: different '
                'clocks'), ''
    return '', ''


class DangerNode(Node):
    def __init__(self):
        super().__init__('danger')
        self.config = self._declare_config()
        values = declare_all(self, NODE_PARAMETERS)
        for name in ('max_ego_speed_age_s', 'tracks_timeout_s', 'max_ego_speed_mps',
                     'max_tracks_delay_s', 'replay_clock_offset_s'):
            if not (isinstance(values[name], float) and values[name] > 0.0):
                raise NodeConfigurationError(
                    f'parameter {name}={values[name]!r}: expected a number > 0')
        if values['node_clock_check'] not in ('auto', 'strict', 'off'):
            raise NodeConfigurationError(
                f'parameter node_clock_check={values["node_clock_check"]!r}: expected '
                '"auto", "strict" or "off"')
        max_age, fallback = values['max_ego_speed_age_s'], values['fallback_ego_speed_mps']
        self.tracks_timeout_s = values['tracks_timeout_s']
        self.clock_check = (values['max_tracks_delay_s'], values['node_clock_check'],
                            values['replay_clock_offset_s'])
        self.frame_id = values['frame_id']
        self.evaluator = DangerEvaluator(self.config)
        self.ego = EgoSpeedBuffer(max_age, fallback, max_speed_mps=values['max_ego_speed_mps'])
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.last_tracks_received_ns = None
        self.last_header = None
        self.invalid_kind = ''     # what makes the output invalid now; empty when valid
        self.publisher = self.create_publisher(Danger, 'danger', DANGER_QOS)
        self.create_subscription(TrackArray, 'tracks', self.on_tracks, RESULT_QOS)
        self.create_subscription(TwistStamped, 'vehicle/twist', self.on_twist,
                                 STATE_SUBSCRIBER_QOS)
        self.create_timer(self.tracks_timeout_s / 2.0, self.check_tracks_arriving,
                          clock=self.steady)
        self.get_logger().info(
            f'ready: profile {self.config.profile}, max ego speed age {max_age} s, tracks '
            f'timeout {self.tracks_timeout_s} s'
            + (f', FALLBACK ego speed {fallback} m/s (tests only)' if fallback >= 0 else ''))

    def _declare_config(self):
        try:
            values = {name: declare(self, name, default, f'{text} (default from {source})')
                      for name, default, text, source in parameter_fields()}
            defaults = DangerConfig().vulnerability
            values['vulnerability'] = {
                cls: float(declare(self, f'vulnerability.{cls}', value,
                                   f'vulnerability of class {cls}'))
                for cls, value in defaults.items()}
            values['class_width_m'] = {
                cls: float(declare(self, f'class_width_m.{cls}', value,
                                   f'width prior of class {cls} [m]'))
                for cls, value in DangerConfig().class_width_m.items()}
            for name in ('attention_distance_range_m', 'safe_distance_range_m', 'ttc_levels_s',
                         'warning_deceleration_levels_mps2', 'level_confidence_sigma'):
                values[name] = [float(v) for v in values[name]]
            return DangerConfig(**values).validate()
        except (ValueError, TypeError) as error:
            raise NodeConfigurationError(str(error)) from None

    def on_twist(self, msg):
        problem = self.ego.add(stamp_to_sec(msg.header.stamp), float(msg.twist.linear.x))
        if problem:
            self.get_logger().warning(f'ignoring vehicle/twist: {problem}',
                                      throttle_duration_sec=5.0)

    def on_tracks(self, msg):
        self.last_tracks_received_ns = self.steady.now().nanoseconds
        self.last_header = msg.header
        header = Header(stamp=msg.header.stamp, frame_id=self.frame_id)
        stamp_s = stamp_to_sec(msg.header.stamp)
        lag_s = (self.get_clock().now().nanoseconds - stamp_to_ns(msg.header.stamp)) * 1e-9
        stale, clock_note = clock_problem(lag_s, *self.clock_check)
        if stale:
            self.publish_invalid(header, stale, kind='stale tracks')
            return
        ego = self.ego.speed_for(stamp_s)
        speed = ego.speed_mps if ego.valid else None
        try:
            frame = self.evaluator.evaluate(stamp_s, speed,
                                            [from_track(t) for t in msg.tracks])
        except Exception as error:  # one bad frame must not stop the node
            self.publish_invalid(header, f'evaluation failed: {error!r}', kind='error')
            return
        kind = '' if ego.valid else 'ego speed'
        if kind != self.invalid_kind:
            if kind:
                self.get_logger().warning(f'danger DEGRADED (no ego speed): {ego.reason}')
            else:
                self.get_logger().info(f'danger valid (was: {self.invalid_kind})')
            self.invalid_kind = kind
        skipped = ([] if ego.valid else [f'ego_speed: {ego.reason}']) \
            + list(frame.skipped_criteria) + ([clock_note] if clock_note else [])
        out = Danger(header=header, valid=True, profile=self.config.profile,
                     ego_speed_valid=bool(ego.valid),
                     ego_speed_mps=float(speed) if ego.valid else 0.0,
                     skipped_criteria=skipped, max_danger=float(frame.max_danger),
                     max_danger_track_id=int(frame.max_danger_track_id),
                     haptic_level=int(frame.haptic_level))
        out.objects = [to_danger_object(r) for r in frame.objects]
        self.publisher.publish(out)

    def check_tracks_arriving(self):
        if self.last_tracks_received_ns is None:
            # Nothing received yet: no data clock to stay on, so the node clock stamps it.
            self.publish_invalid(Header(stamp=self.get_clock().now().to_msg(),
                                        frame_id=self.frame_id),
                                 'no tracks received yet on tracks', kind='no tracks')
            return
        silent_ns = self.steady.now().nanoseconds - self.last_tracks_received_ns
        if silent_ns * 1e-9 <= self.tracks_timeout_s:
            return
        # Stay on the data clock: the last tracks' stamp plus the time since they arrived.
        last = self.last_header
        header = Header(frame_id=self.frame_id,
                        stamp=ns_to_stamp(stamp_to_ns(last.stamp) + silent_ns))
        self.publish_invalid(header, f'no tracks for {silent_ns * 1e-9:.2f} s '
                             f'(tracks_timeout_s = {self.tracks_timeout_s} s)', kind='no tracks')

    def publish_invalid(self, header, reason, kind):
        """Publish valid=false; log when the kind of problem changes (no flooding)."""
        if kind != self.invalid_kind:
            self.get_logger().warning(f'danger INVALID: {reason}')
            self.invalid_kind = kind
        self.evaluator.reset()      # no hysteresis or acceleration across a gap
        self.publisher.publish(Danger(header=header, valid=False, invalid_reason=reason,
                                      profile=self.config.profile, ego_speed_valid=False))


def main(args=None):
    return run_node(DangerNode, args=args)
