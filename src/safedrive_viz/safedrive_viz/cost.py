# SPDX-License-Identifier: Apache-2.0
"""python -m safedrive_viz.cost [TRACKS] [FRAMES]: CPU time the viz node spends per frame.

Builds the messages of one frame (overlays and markers of TRACKS synthetic tracks, each
updated by a detection and with a valid D) FRAMES times in this process, as the node does
for each /danger; DDS serialization and sending are not included.
"""
import sys
import time


def frame_cost_ms(track_count=10, frames=200):
    from safedrive_msgs.msg import (Danger, DangerObject, Detection2D, Detection2DArray,
                                    Track, TrackArray)
    from safedrive_viz import node, overlay

    tracks = TrackArray()
    for i in range(track_count):
        track = Track(id=i, class_name='Car', state=Track.STATE_CONFIRMED,
                      longitudinal_m=10.0 + i, lateral_m=1.0, length_m=4.0, width_m=1.8)
        track.last_measurement.detection = Detection2D(
            center_x=100.0 + 50 * i, center_y=200.0, size_x=80.0, size_y=60.0)
        tracks.tracks.append(track)
    danger = Danger(valid=True, objects=[DangerObject(track_id=i, danger=float(i))
                                         for i in range(track_count)])
    detections = Detection2DArray(detections=[t.last_measurement.detection
                                              for t in tracks.tracks])

    class Settings:   # what the node's methods read of the node
        values = {'camera_frame': 'camera_optical_frame', 'vehicle_frame': 'base_link'}

    started = time.process_time()
    for _ in range(frames):
        views = node.track_views(tracks, danger)
        strokes = overlay.image_strokes(views, [node.box_of(d) for d in detections.detections],
                                        node.status_of(danger))
        node.VizNode.image_marker(Settings, tracks.header.stamp, detections, strokes)
        node.VizNode.marker_array(Settings, tracks, views, None)
    return (time.process_time() - started) / frames * 1e3


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    tracks, frames = (int(argv[0]) if argv else 10), (int(argv[1]) if len(argv) > 1 else 200)
    print(f'{frame_cost_ms(tracks, frames):.2f} ms CPU per frame with {tracks} tracks '
          f'({frames} frames)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
