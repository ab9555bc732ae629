# SPDX-License-Identifier: Apache-2.0
"""safedrive-viz: what Foxglove and RViz draw without custom panels.

In: detections, ranged_objects, tracks, danger (all stamped with their camera image).
Out, once per frame when its danger arrives (or its tracks, if danger never comes):
- `viz/image_markers` visualization_msgs/ImageMarker, one LINE_LIST per frame in the
  image's frame: detection boxes, tracked boxes with '#id range D' labels coloured by D,
  a status line when the frame's danger is invalid or missing;
- `viz/tracks` visualization_msgs/MarkerArray in base_link: a DELETEALL, then a box and
  a label per track coloured by D, the measurements as points;
- `/tf_static` (latched): base_link -> camera optical frame from the camera mount.
A display needs no more than `max_rate_hz` frames a second (steady clock, so also in a
faster-than-real-time replay): a frame that comes sooner after the last drawn one is
skipped, unless its status (valid / invalid / no danger) differs from the last drawn
frame's, so a change of state is never held back.
"""
from collections import OrderedDict
import math
import time

from builtin_interfaces.msg import Duration
from geometry_msgs.msg import Point, TransformStamped
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from safedrive_common.kitti import CAMERA_HEIGHT_M, CAMERA_TO_BUMPER_M
from safedrive_common.node_main import NodeConfigurationError, run_node
from safedrive_common.params import declare_all
from safedrive_common.qos import RESULT_QOS
from safedrive_common.stamps import stamp_to_ns
from safedrive_msgs.msg import Danger, Detection2DArray, RangedObjectArray, Track, TrackArray
from safedrive_viz import overlay
from safedrive_viz.static_tf import mount_transform
from std_msgs.msg import ColorRGBA
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import ImageMarker, Marker, MarkerArray

PARAMETERS = [
    ('vehicle_frame', 'base_link', 'frame of tracks and ranged objects (REP 103)'),
    ('camera_frame', 'camera_optical_frame',
     'image frame, used when the detections carry none'),
    ('publish_camera_tf', True, 'publish base_link -> camera_frame on /tf_static'),
    ('camera_height_m', CAMERA_HEIGHT_M, 'camera above the road [m] (ranging: the same)'),
    ('camera_to_bumper_m', CAMERA_TO_BUMPER_M,
     'camera behind the front bumper [m] (ranging: the same)'),
    ('label_height_px', 12.0, 'height of the labels on the image [px]'),
    ('max_pending_frames', 30, 'frames kept while waiting for their danger'),
    ('max_rate_hz', 15.0, 'most frames drawn per second (steady clock; a change of '
     'status is always drawn); 0: every frame'),
]
STATIC_TF_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                           durability=DurabilityPolicy.TRANSIENT_LOCAL)
INVALID_RGB = (1.0, 0.2, 0.2)


def colour(rgb, alpha=1.0):
    return ColorRGBA(r=float(rgb[0]), g=float(rgb[1]), b=float(rgb[2]), a=float(alpha))


def box_of(detection):
    half_w, half_h = detection.size_x / 2.0, detection.size_y / 2.0
    return (detection.center_x - half_w, detection.center_y - half_h,
            detection.center_x + half_w, detection.center_y + half_h)


def track_views(tracks_msg, danger_msg):
    """overlay.TrackView per track; D only from a valid danger of this frame."""
    valid = danger_msg is not None and danger_msg.valid
    by_id = {o.track_id: float(o.danger) for o in danger_msg.objects} if valid else {}
    views = []
    for track in tracks_msg.tracks:
        updated = track.missed_frames == 0 and track.last_measurement.detection.size_x > 0
        views.append(overlay.TrackView(
            track_id=int(track.id), class_name=track.class_name,
            longitudinal_m=float(track.longitudinal_m), lateral_m=float(track.lateral_m),
            length_m=float(track.length_m), width_m=float(track.width_m),
            confirmed=track.state != Track.STATE_TENTATIVE,
            box=box_of(track.last_measurement.detection) if updated else None,
            danger=by_id.get(track.id)))
    return views


def status_of(danger_msg):
    if danger_msg is None:
        return ('NO DANGER DATA', INVALID_RGB)
    if not danger_msg.valid:
        return ('INVALID: ' + (danger_msg.invalid_reason or 'no reason')[:60], INVALID_RGB)
    return None


class VizNode(Node):

    def __init__(self):
        super().__init__('viz')
        self.values = declare_all(self, PARAMETERS)
        if self.values['max_pending_frames'] < 1:
            raise NodeConfigurationError('max_pending_frames must be >= 1')
        rate = self.values['max_rate_hz']
        if not (math.isfinite(rate) and rate >= 0):
            raise NodeConfigurationError(f'max_rate_hz must be >= 0 (0: every frame), not {rate}')
        self.min_period_s = 1.0 / rate if rate > 0 else 0.0
        self.last_drawn = None   # (steady time [s], status) of the last frame drawn
        self.frames = OrderedDict()   # stamp ns -> {'detections', 'ranged', 'tracks'}
        self.image_pub = self.create_publisher(ImageMarker, 'viz/image_markers', RESULT_QOS)
        self.marker_pub = self.create_publisher(MarkerArray, 'viz/tracks', RESULT_QOS)
        for msg_type, topic, key in ((Detection2DArray, 'detections', 'detections'),
                                     (RangedObjectArray, 'ranged_objects', 'ranged'),
                                     (TrackArray, 'tracks', 'tracks')):
            self.create_subscription(msg_type, topic, self._store(key), RESULT_QOS)
        self.create_subscription(Danger, 'danger', self.on_danger, RESULT_QOS)
        self.tf_pub = None
        if self.values['publish_camera_tf']:
            try:
                self.tf_pub = self._publish_camera_tf()
            except ValueError as error:
                raise NodeConfigurationError(str(error)) from None

    def _publish_camera_tf(self):
        translation, rotation = mount_transform(self.values['camera_height_m'],
                                                self.values['camera_to_bumper_m'])
        edge = TransformStamped()
        edge.header.stamp = self.get_clock().now().to_msg()
        edge.header.frame_id = self.values['vehicle_frame']
        edge.child_frame_id = self.values['camera_frame']
        t, q = edge.transform.translation, edge.transform.rotation
        t.x, t.y, t.z = translation
        q.x, q.y, q.z, q.w = rotation
        publisher = self.create_publisher(TFMessage, '/tf_static', STATIC_TF_QOS)
        publisher.publish(TFMessage(transforms=[edge]))
        return publisher

    def _store(self, key):
        def store(msg):
            stamp = stamp_to_ns(msg.header.stamp)
            self.frames.setdefault(stamp, {})[key] = msg
            self.frames.move_to_end(stamp)
            while len(self.frames) > self.values['max_pending_frames']:
                _, old = self.frames.popitem(last=False)
                if 'tracks' in old:   # its danger never came: draw it as unknown
                    self.publish(old, None)
        return store

    def on_danger(self, msg):
        frame = self.frames.pop(stamp_to_ns(msg.header.stamp), None)
        if frame is not None and 'tracks' in frame:
            self.publish(frame, msg)

    def due(self, status, now_s):
        """Draw this frame? Not sooner than min_period_s after the last, unless the status
        changed."""
        if self.last_drawn is not None:
            last_s, last_status = self.last_drawn
            if now_s - last_s < self.min_period_s and status == last_status:
                return False
        self.last_drawn = (now_s, status)
        return True

    def publish(self, frame, danger_msg):
        status = status_of(danger_msg)
        if not self.due(status, time.monotonic()):
            return
        tracks_msg = frame['tracks']
        views = track_views(tracks_msg, danger_msg)
        detections = frame.get('detections')
        boxes = [box_of(d) for d in detections.detections] if detections is not None else []
        strokes = overlay.image_strokes(views, boxes, status,
                                        self.values['label_height_px'])
        self.image_pub.publish(self.image_marker(tracks_msg.header.stamp, detections, strokes))
        self.marker_pub.publish(self.marker_array(tracks_msg, views, frame.get('ranged')))

    def image_marker(self, stamp, detections, strokes):
        marker = ImageMarker()
        marker.header.stamp = stamp
        marker.header.frame_id = (detections.header.frame_id if detections is not None
                                  and detections.header.frame_id
                                  else self.values['camera_frame'])
        marker.ns, marker.id = 'safedrive', 0
        marker.type, marker.action = ImageMarker.LINE_LIST, ImageMarker.ADD
        marker.scale = 2.0
        marker.lifetime = Duration(sec=0, nanosec=0)
        marker.outline_color = colour((1.0, 1.0, 1.0))
        points, colours = [], []   # assigned once: each assignment checks the whole list
        for stroke in strokes:
            rgba = colour(stroke.rgb)
            for (x0, y0), (x1, y1) in stroke.segments:
                points += [Point(x=float(x0), y=float(y0)), Point(x=float(x1), y=float(y1))]
                colours += [rgba, rgba]
        marker.points, marker.outline_colors = points, colours
        return marker

    def marker_array(self, tracks_msg, views, ranged_msg):
        header = tracks_msg.header
        frame_id = header.frame_id or self.values['vehicle_frame']
        clear = Marker(action=Marker.DELETEALL)
        clear.header.stamp, clear.header.frame_id = header.stamp, frame_id
        markers = [clear]
        for shape in overlay.world_shapes(views):
            marker = Marker(ns='tracks' if shape.kind == 'cube' else 'labels',
                            id=int(shape.marker_id), action=Marker.ADD,
                            type=Marker.CUBE if shape.kind == 'cube'
                            else Marker.TEXT_VIEW_FACING, text=shape.text)
            marker.header.stamp, marker.header.frame_id = header.stamp, frame_id
            p = marker.pose.position
            p.x, p.y, p.z = (float(v) for v in shape.position)
            marker.pose.orientation.w = 1.0
            s = marker.scale
            s.x, s.y, s.z = (float(v) for v in shape.size)
            marker.color = colour(shape.rgba[:3], shape.rgba[3])
            markers.append(marker)
        if ranged_msg is not None and ranged_msg.objects:
            points = Marker(ns='measurements', id=0, action=Marker.ADD,
                            type=Marker.SPHERE_LIST)
            points.header.stamp = header.stamp
            points.header.frame_id = ranged_msg.header.frame_id or frame_id
            points.pose.orientation.w = 1.0
            points.scale.x = points.scale.y = points.scale.z = 0.4
            points.color = colour(overlay.DETECTION_RGB, 0.9)
            points.points = [Point(x=float(o.longitudinal_m), y=float(o.lateral_m), z=0.2)
                             for o in ranged_msg.objects
                             if math.isfinite(o.longitudinal_m) and math.isfinite(o.lateral_m)]
            markers.append(points)
        return MarkerArray(markers=markers)


def main(args=None):
    return run_node(VizNode, args)


if __name__ == '__main__':
    import sys
    sys.exit(main())
