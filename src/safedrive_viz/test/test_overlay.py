# SPDX-License-Identifier: Apache-2.0
"""The drawing core: colours, stroke font, boxes and labels, 3D shapes, the mount TF."""
import math

import numpy as np
import pytest
from safedrive_viz import overlay
from safedrive_viz.static_tf import apply, mount_transform


def test_colour_goes_from_green_to_red_and_grey_when_unknown():
    assert overlay.danger_rgb(0.0) == (0.0, 1.0, 0.0)
    assert overlay.danger_rgb(10.0) == (1.0, 0.0, 0.0)
    assert overlay.danger_rgb(25.0) == (1.0, 0.0, 0.0)
    assert overlay.danger_rgb(None) == overlay.danger_rgb(math.nan) == overlay.UNKNOWN_RGB
    assert overlay.danger_bgr255(10.0) == (0, 0, 255)


def test_every_label_character_has_a_glyph_inside_its_cell():
    label = overlay.track_label(12, -3.25, 7.04) + ' ' + overlay.track_label(3, 40.0, None)
    assert label == '#12 -3.2m D7.0 #3 40.0m D?'
    fallback = overlay.text_segments('?', 0, 0, 6)
    for char in set(label + 'NO DANGER DATA INVALID: stale tracks 0123456789'):
        segments = overlay.text_segments(char, 100.0, 50.0, 12.0)
        if char != ' ':
            assert segments and (char == '?' or segments != overlay.text_segments(
                '?', 100.0, 50.0, 12.0)), char
        xs = [x for segment in segments for x, _ in segment]
        ys = [y for segment in segments for _, y in segment]
        assert all(100.0 <= x <= 100.0 + 8.0 for x in xs), char
        assert all(38.0 <= y <= 50.0 + 4.0 for y in ys), char   # descenders below
    assert fallback
    assert overlay.text_width_px('abc', 12.0) == pytest.approx(36.0)


def test_strokes_hold_detections_tracked_boxes_with_labels_and_the_status():
    tracked = overlay.TrackView(7, 'Car', 12.3, -0.4, 4.0, 1.8, True,
                                box=(100.0, 150.0, 200.0, 230.0), danger=8.0)
    coasting = overlay.TrackView(8, 'Car', 30.0, 3.0, 4.0, 1.8, True, box=None, danger=1.0)
    strokes = overlay.image_strokes([tracked, coasting], [(10, 20, 30, 40)],
                                    ('INVALID: stale', (1, 0, 0)))
    assert [s.rgb for s in strokes] == [overlay.DETECTION_RGB, overlay.danger_rgb(8.0),
                                        (1, 0, 0)]
    detection, track, status = strokes
    assert detection.segments == overlay.box_segments(10, 20, 30, 40)
    assert track.segments[:4] == overlay.box_segments(100.0, 150.0, 200.0, 230.0)
    label = track.segments[4:]
    assert label == overlay.text_segments('#7 12.3m D8.0', 100.0, 147.0, 12.0)
    assert max(y for s in label for _, y in s) <= 150.0   # above the box
    assert status.segments == overlay.text_segments('INVALID: stale', 6.0, 22.0, 16.0)


def test_world_shapes_put_the_box_behind_the_near_face():
    track = overlay.TrackView(7, 'Pedestrian', 10.0, 2.0, 0.8, 0.6, False, danger=None)
    cube, text = overlay.world_shapes([track])
    assert cube.kind == 'cube' and cube.position == pytest.approx((10.4, 2.0, 0.875))
    assert cube.size == pytest.approx((0.8, 0.6, 1.75))
    assert cube.rgba == (*overlay.UNKNOWN_RGB, 0.3)   # tentative: faint
    assert text.kind == 'text' and text.text == 'Pedestrian #7 10.0m D?'


def test_mount_transform_puts_the_camera_above_and_behind_the_bumper():
    translation, quaternion = mount_transform(1.65, 1.65)
    assert translation == pytest.approx((-1.65, 0.0, 1.65))
    assert np.linalg.norm(quaternion) == pytest.approx(1.0)
    # optical z (forward) -> base_link +x, optical x (right) -> -y, optical y (down) -> -z
    points = apply(translation, quaternion, [[0, 0, 10], [1, 0, 0], [0, 1, 0]])
    assert points == pytest.approx(np.array([[8.35, 0, 1.65], [-1.65, -1, 1.65],
                                             [-1.65, 0, 0.65]]))
    with pytest.raises(ValueError, match='camera_height_m'):
        mount_transform(0.0, 1.0)


def test_the_cost_tool_builds_real_frames():
    from safedrive_viz import cost
    assert cost.frame_cost_ms(track_count=3, frames=2) > 0
