# SPDX-License-Identifier: Apache-2.0
"""What the viz node draws, as plain data (no ROS): line segments on the image, shapes in
the vehicle frame, colours by danger D.

Image overlays are line segments only, because visualization_msgs/ImageMarker (what
Foxglove and RViz overlay on an image without custom panels) has no text type: labels
are drawn with a small stroke font (digits, a few letters and signs) as LINE_LIST points.
"""
from dataclasses import dataclass
import math

# Green (D = 0) to red (D = 10); grey for "D unknown" (no valid /danger for the frame).
UNKNOWN_RGB = (0.6, 0.6, 0.6)
DETECTION_RGB = (0.3, 0.7, 1.0)

# Typical heights [m] of KITTI classes, only for drawing boxes in 3D (not measured).
CLASS_HEIGHT_M = {'Car': 1.5, 'Van': 2.0, 'Truck': 3.2, 'Tram': 3.4, 'Pedestrian': 1.75,
                  'Cyclist': 1.7, 'Misc': 1.5}


def danger_rgb(d):
    """(r, g, b) in 0..1 for danger D (NaN or None: grey)."""
    if d is None or not math.isfinite(d):
        return UNKNOWN_RGB
    f = min(max(d / 10.0, 0.0), 1.0)
    return (f, 1.0 - f, 0.0)


def danger_bgr255(d):
    """The same colour as OpenCV wants it."""
    r, g, b = danger_rgb(d)
    return (int(255 * b), int(255 * g), int(255 * r))


def track_label(track_id, range_m, d):
    """'#7 12.3m D4.2' ('D?' when the frame's danger is unknown)."""
    danger = f'D{d:.1f}' if d is not None and math.isfinite(d) else 'D?'
    return f'#{track_id} {range_m:.1f}m {danger}'


# Stroke font on a 4 x 6 grid (x right, y down from the top of the glyph): segments.
_GLYPHS = {
    '0': '00-40 40-46 46-06 06-00 06-40', '1': '10-20 20-26 06-46',
    '2': '00-40 40-43 43-03 03-06 06-46', '3': '00-40 40-46 46-06 03-43',
    '4': '00-03 03-43 40-46', '5': '40-00 00-03 03-43 43-46 46-06',
    '6': '40-00 00-06 06-46 46-43 43-03', '7': '00-40 40-16',
    '8': '00-40 40-46 46-06 06-00 03-43', '9': '43-03 03-00 00-40 40-46 46-06',
    '.': '15-16', '-': '03-43', '+': '03-43 21-25', '#': '10-16 30-36 02-42 04-44',
    '?': '01-10 10-30 30-41 41-42 42-23 23-24 25-26', 'm': '06-03 03-43 43-46 23-26',
    'D': '00-30 30-42 42-44 44-36 36-06 06-00', 'F': '40-00 00-06 03-33',
    'I': '00-40 20-26 06-46', 'N': '06-00 00-46 46-40', 'V': '00-26 26-40',
    'A': '06-20 20-46 14-34', 'L': '00-06 06-46', 'E': '40-00 00-06 06-46 03-33',
    'B': '00-06 00-30 30-41 41-32 03-32 32-44 44-36 36-06', 'a': '13-33 33-36 36-06 06-04 04-34',
    'x': '02-46 42-06', 's': '43-03 03-04 04-44 44-46 46-06', 'o': '03-43 43-46 46-06 06-03',
    'n': '06-03 03-43 43-46', 'd': '40-46 46-06 06-03 03-43', 'e': '04-44 44-43 43-03 03-06 06-46',
    'g': '43-03 03-05 05-45 43-48 48-08', 'r': '06-03 03-43', 'l': '10-16', 'i': '12-16 10-11',
    'h': '00-06 03-43 43-46', 't': '10-16 16-36 02-32', 'c': '43-03 03-06 06-46',
    'y': '03-15 43-08', 'u': '03-06 06-46 46-43', 'p': '08-03 03-43 43-46 46-06',
    'k': '00-06 05-43 14-46', 'w': '03-06 06-24 24-46 46-43', 'v': '03-26 26-43',
    'f': '40-20 20-26 03-33', 'b': '00-06 06-46 46-43 43-03', ':': '11-12 14-15',
    'C': '40-00 00-06 06-46', 'H': '00-06 40-46 03-43', 'P': '06-00 00-40 40-43 43-03',
    'S': '40-00 00-03 03-43 43-46 46-06', 'T': '00-40 20-26', 'U': '00-06 06-46 46-40',
    'M': '06-00 00-23 23-40 40-46', 'O': '00-40 40-46 46-06 06-00',
    'R': '06-00 00-40 40-43 43-03 03-46',
    'G': '40-00 00-06 06-46 46-43 43-23', 'K': '00-06 03-40 03-46', 'Y': '00-23 40-23 23-26',
    'W': '00-06 06-23 23-46 46-40', 'Z': '00-40 40-06 06-46', 'J': '40-46 46-06 06-04',
    'Q': '00-40 40-46 46-06 06-00 24-47', 'X': '00-46 40-06', '/': '06-40', '(': '20-03 03-26',
    ')': '20-43 43-26', '=': '02-42 04-44', '>': '01-43 43-05', '<': '41-03 03-45', ' ': '',
}
_GLYPH_SEGMENTS = {
    ch: [((int(a[0]), int(a[1])), (int(b[0]), int(b[1])))
         for a, b in (s.split('-') for s in spec.split())]
    for ch, spec in _GLYPHS.items()}
_ADVANCE = 6   # grid units from one glyph to the next


def text_segments(text, left_px, bottom_px, height_px):
    """Line segments [((x0, y0), (x1, y1)), ...] in pixels of `text`; unknown characters
    become '?'. The text's baseline is at bottom_px (image rows grow downwards)."""
    unit = height_px / 6.0
    top = bottom_px - height_px
    segments = []
    for index, char in enumerate(text):
        x0 = left_px + index * _ADVANCE * unit
        for (ax, ay), (bx, by) in _GLYPH_SEGMENTS.get(char, _GLYPH_SEGMENTS['?']):
            segments.append(((x0 + ax * unit, top + ay * unit), (x0 + bx * unit, top + by * unit)))
    return segments


def text_width_px(text, height_px):
    return len(text) * _ADVANCE * height_px / 6.0


def box_segments(x1, y1, x2, y2):
    corners = [(x1, y1), (x2, y1), (x2, y2), (x1, y2)]
    return [(corners[i], corners[(i + 1) % 4]) for i in range(4)]


@dataclass
class TrackView:
    """What the overlays need of one track (from safedrive_msgs/Track and its danger)."""

    track_id: int
    class_name: str
    longitudinal_m: float
    lateral_m: float
    length_m: float
    width_m: float
    confirmed: bool
    box: tuple = None        # (x1, y1, x2, y2) px of the detection that updated it now
    danger: float = None     # D of this frame; None when unknown


@dataclass
class Stroke:
    """A set of image line segments in one colour."""

    segments: list
    rgb: tuple


def image_strokes(tracks, detection_boxes=(), status=None, label_height_px=12.0):
    """Strokes for one frame: every detection (thin, blue), each track updated in this
    frame (box and label in its D colour), and a status line at the top left."""
    boxes = [box for box in detection_boxes if all(math.isfinite(v) for v in box)]
    strokes = [Stroke([s for box in boxes for s in box_segments(*box)], DETECTION_RGB)]
    for track in tracks:
        if track.box is None or not all(math.isfinite(v) for v in track.box):
            continue
        x1, y1, x2, y2 = track.box
        label = track_label(track.track_id, track.longitudinal_m, track.danger)
        bottom = max(y1 - 3.0, label_height_px + 2.0)
        strokes.append(Stroke(box_segments(x1, y1, x2, y2)
                              + text_segments(label, x1, bottom, label_height_px),
                              danger_rgb(track.danger)))
    if status:
        text, rgb = status
        strokes.append(Stroke(text_segments(text, 6.0, 6.0 + 16.0, 16.0), rgb))
    return [s for s in strokes if s.segments]


@dataclass
class Shape:
    """One 3D marker in the vehicle frame: a box (centre, size) or a text."""

    kind: str               # 'cube' or 'text'
    marker_id: int
    position: tuple         # (x, y, z) [m]
    size: tuple             # (x, y, z) [m]; text: (0, 0, text height)
    rgba: tuple
    text: str = ''


def world_shapes(tracks):
    """A box per track (near face at its range, as ranging measures it) and a label."""
    shapes = []
    for track in tracks:
        if not (math.isfinite(track.longitudinal_m) and math.isfinite(track.lateral_m)):
            continue   # nothing to place (a bad message must not break the 3D view)
        height = CLASS_HEIGHT_M.get(track.class_name, 1.5)
        length = track.length_m if 0 < track.length_m < 30 else 4.0   # NaN: the default
        width = track.width_m if 0 < track.width_m < 10 else 1.8
        alpha = 0.8 if track.confirmed else 0.3
        centre = (track.longitudinal_m + length / 2, track.lateral_m, height / 2)
        shapes.append(Shape('cube', track.track_id, centre, (length, width, height),
                            (*danger_rgb(track.danger), alpha)))
        shapes.append(Shape('text', track.track_id,
                            (centre[0], centre[1], height + 0.6), (0.0, 0.0, 0.6),
                            (1.0, 1.0, 1.0, 1.0),
                            f'{track.class_name} ' + track_label(
                                track.track_id, track.longitudinal_m, track.danger)))
    return shapes
