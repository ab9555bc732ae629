# SPDX-License-Identifier: Apache-2.0
"""The tracker judged on real KITTI tracks (label_02 of the KITTI tracking benchmark).

Per sequence the labelled objects (DontCare left out) are the truth, in the vehicle frame
of the ranging camera model (the sequence's P2, the ranging node's mount): the centre of
each 3D box's face nearest the bumper, which is what ranging measures and the tracker
publishes. Two inputs feed the tracker:
- 'truth': those same near-face points (the tracker alone is judged; no ranging error),
  reported with a sigma of TRUTH_STD_M, about the labels' own accuracy (3D boxes fitted
  to lidar points), as a perfect ranging would report it;
- 'ranged': the label's 2D boxes ranged by the ranging core (range_boxes with the ranging
  node's defaults), with ranging's per-object sigma when it reports one.
Both get the ranging statuses (BEYOND_MAX_RANGE past the ranging limit), so the tracker
sees what the graph would give it with a perfect detector.

Scoring: CLEAR-MOT and IDF1 by motmetrics on the ground plane (Euclidean distance, 2 m
gate) against the published (confirmed and coasting) tracks. Truth beyond the ranging limit
is neither a miss nor makes a false positive: a track within the gate of it is dropped from
the frame before scoring, like KITTI's DontCare. Velocity truth: the 3D box centres
differenced over 0.5 s (mean of the two 5-frame differences centred on the frame), so it
is the object's motion, not the near face's; compared on matched tracks in state
CONFIRMED. KITTI tracking has no ego motion data: velocities are relative to the camera.
Frames are stamped at `period_s` (10 Hz, the benchmark's rate; the label files carry no
time).
"""
from dataclasses import dataclass, field
import math

import numpy as np
from safedrive_common.kitti import tracking_sequences
from safedrive_common.scenarios import Measurement, STATUS_BEYOND_MAX_RANGE, STATUS_OK
from safedrive_tracker.core import make_tracker, STATE_CONFIRMED, STATE_TENTATIVE

INPUTS = ('truth', 'ranged')
GATE_M = 2.0
TRUTH_STD_M = 0.3            # sigma the 'truth' input reports, both axes [m]
PERIOD_S = 0.1
VELOCITY_BASE_S = 0.5        # truth velocity: positions differenced over this time
CROSSING_MPS = 5.0           # an object whose truth |lateral velocity| reaches this crosses
GOOD_VELOCITY_RMS_MPS = 2.0  # share of tracks with RMS velocity error under this
MOSTLY_TRACKED = 0.8         # CLEAR-MOT's mostly tracked / mostly lost ratios
MOSTLY_LOST = 0.2
METRICS = ['num_frames', 'num_unique_objects', 'num_objects', 'num_matches', 'num_misses',
           'num_false_positives', 'num_switches', 'num_fragmentations', 'mostly_tracked',
           'mostly_lost', 'mota', 'idf1']


@dataclass
class TruthObject:
    truth_id: int
    class_name: str
    face_xy: tuple            # vehicle (x, y) of the near face's centre [m]
    centre_xy: tuple          # vehicle (x, y) of the 3D box centre [m]
    box: tuple                # label's image box (x1, y1, x2, y2) [px]
    ignored: bool = False     # beyond the ranging limit: neither missed nor a FP's cause
    velocity_xy: tuple = (math.nan, math.nan)   # truth velocity [m/s], NaN near the ends


@dataclass
class SequenceData:
    name: str
    camera: object            # safedrive_ranging CameraModel
    frames: list              # per frame: list[TruthObject]
    max_range_m: float


def image_size(sequence):
    """(width, height): KITTI label boxes are clipped to the image, so the largest box
    edge is the last pixel; at least 2 * the principal point (a sequence of far objects)."""
    boxes = np.array([label.label.box for label in sequence.labels if label.track_id >= 0]
                     ).reshape(-1, 4)
    P = sequence.calibration.P2
    width = max(boxes[:, 2].max(initial=0.0) + 1.0, 2.0 * P[0, 2])
    height = max(boxes[:, 3].max(initial=0.0) + 1.0, 2.0 * P[1, 2])
    return int(round(width)), int(round(height))


def load_sequence(sequence, mount, max_range_m, period_s=PERIOD_S):
    """SequenceData of one KITTI TrackingSequence, truth in the vehicle frame."""
    from safedrive_ranging.camera_model import CameraModel
    from safedrive_ranging.evaluation import kitti_label_truth

    camera = CameraModel(sequence.calibration.P2, mount, image_size(sequence))
    frames = []
    for _, labels in sorted(sequence.frames().items()):
        objects = []
        for item in labels:
            if item.track_id < 0 or item.label.type == 'DontCare':
                continue
            label = item.label
            face = kitti_label_truth(label, camera)
            centre = camera.reference_to_vehicle(np.array([label.location]))[0]
            objects.append(TruthObject(
                item.track_id, label.type, (face.longitudinal_m, face.lateral_m),
                (float(centre[0]), float(centre[1])), tuple(label.box),
                ignored=face.longitudinal_m > max_range_m))
        frames.append(objects)
    _truth_velocities(frames, period_s)
    return SequenceData(sequence.name, camera, frames, max_range_m)


def _truth_velocities(frames, period_s):
    steps = int(round(VELOCITY_BASE_S / period_s))      # 5 frames at 10 Hz
    centres = {}
    for index, objects in enumerate(frames):
        for obj in objects:
            centres[obj.truth_id, index] = np.array(obj.centre_xy)
    for index, objects in enumerate(frames):
        for obj in objects:
            # Two differences over `steps` frames, ending half a step either side of the
            # frame: their mean is centred on it.
            diffs = []
            for start in (index - steps // 2 - steps % 2, index - steps // 2):
                a, b = centres.get((obj.truth_id, start)), centres.get(
                    (obj.truth_id, start + steps))
                if a is not None and b is not None:
                    diffs.append((b - a) / (steps * period_s))
            if len(diffs) == 2:
                obj.velocity_xy = tuple(float(v) for v in np.mean(diffs, axis=0))


def measurements(data, input_kind, ranging_config):
    """Per frame, the Measurements the tracker gets (truth_id set for diagnostics)."""
    if input_kind not in INPUTS:
        raise ValueError(f'input {input_kind!r}; expected one of {INPUTS}')
    result = []
    for objects in data.frames:
        if input_kind == 'truth':
            result.append([Measurement(
                o.class_name, o.face_xy[0], o.face_xy[1],
                STATUS_BEYOND_MAX_RANGE if o.face_xy[0] > data.max_range_m else STATUS_OK,
                longitudinal_std_m=TRUTH_STD_M, lateral_std_m=TRUTH_STD_M,
                truth_id=o.truth_id) for o in objects])
        else:
            result.append(_ranged(data.camera, objects, ranging_config))
    return result


def _ranged(camera, objects, ranging_config):
    from safedrive_ranging.ranging import range_boxes

    boxes = np.array([o.box for o in objects], float).reshape(-1, 4)
    ranged = range_boxes(camera, boxes, [o.class_name for o in objects], ranging_config)
    nan = np.full(len(objects), np.nan)
    # Per-object sigma and width where this ranging version reports them.
    long_std = getattr(ranged, 'longitudinal_std_m', nan)
    lat_std = getattr(ranged, 'lateral_std_m', nan)
    width = getattr(ranged, 'width_m', nan)
    return [Measurement(o.class_name, float(ranged.longitudinal_m[i]),
                        float(ranged.lateral_m[i]), int(ranged.status[i]),
                        longitudinal_std_m=float(long_std[i]),
                        lateral_std_m=float(lat_std[i]), width_m=float(width[i]),
                        truth_id=o.truth_id)
            for i, o in enumerate(objects)]


def run(tracker, frames_measurements, period_s=PERIOD_S):
    tracker.reset()
    return [tracker.update(index * period_s, frame)
            for index, frame in enumerate(frames_measurements)]


@dataclass
class SequenceScore:
    """motmetrics summary values plus the counts motmetrics has no metric for."""

    values: dict                       # motmetrics metric -> value
    false_tracks: int = 0              # published track ids never matched to truth
    published_tracks: int = 0
    confirm_delays_s: list = field(default_factory=list)   # per truth object
    velocity_errors: list = field(default_factory=list)    # (dvx, dvy, track id)
    crossing_ratios: list = field(default_factory=list)    # tracked share, crossing truth
    accumulator: object = None


def score(data, estimates_per_frame, period_s=PERIOD_S, gate_m=GATE_M):
    """SequenceScore of one run: motmetrics on published tracks, 2 m ground-plane gate."""
    import motmetrics as mm

    acc = mm.MOTAccumulator(auto_id=False)
    result = SequenceScore(values={})
    published_ids = set()
    first_seen, first_matched = {}, {}
    frames_present, frames_tracked, max_lateral_speed = {}, {}, {}
    for index, (objects, estimates) in enumerate(zip(data.frames, estimates_per_frame)):
        tracks = [e for e in estimates if e.state != STATE_TENTATIVE]
        kept = [o for o in objects if not o.ignored]
        ignored = [o for o in objects if o.ignored]
        tracks = _drop_tracks_on_ignored(kept, ignored, tracks, gate_m)
        published_ids |= {t.id for t in tracks}
        truth_xy = np.array([o.face_xy for o in kept]).reshape(-1, 2)
        track_xy = np.array([(t.longitudinal_m, t.lateral_m) for t in tracks]).reshape(-1, 2)
        distances = mm.distances.norm2squared_matrix(truth_xy, track_xy, max_d2=gate_m ** 2)
        acc.update([o.truth_id for o in kept], [t.id for t in tracks], distances,
                   frameid=index)
        matched = _frame_matches(acc, index, [o.truth_id for o in kept])
        by_id = {t.id: t for t in tracks}
        for obj in kept:
            first_seen.setdefault(obj.truth_id, index)
            frames_present[obj.truth_id] = frames_present.get(obj.truth_id, 0) + 1
            if math.isfinite(obj.velocity_xy[1]):
                max_lateral_speed[obj.truth_id] = max(
                    max_lateral_speed.get(obj.truth_id, 0.0), abs(obj.velocity_xy[1]))
            track_id = matched.get(obj.truth_id)
            if track_id is None:
                continue
            first_matched.setdefault(obj.truth_id, index)
            frames_tracked[obj.truth_id] = frames_tracked.get(obj.truth_id, 0) + 1
            track = by_id[track_id]
            if track.state == STATE_CONFIRMED and math.isfinite(obj.velocity_xy[0]):
                result.velocity_errors.append(
                    (track.velocity_longitudinal_mps - obj.velocity_xy[0],
                     track.velocity_lateral_mps - obj.velocity_xy[1], track_id))
    events = acc.mot_events
    matched_ids = set(events.loc[events.Type.isin(['MATCH', 'SWITCH']), 'HId'].dropna())
    result.published_tracks = len(published_ids)
    result.false_tracks = len(published_ids - {int(h) for h in matched_ids})
    result.confirm_delays_s = [(first_matched[t] - first_seen[t]) * period_s
                               for t in first_matched]
    result.crossing_ratios = [frames_tracked.get(t, 0) / frames_present[t]
                              for t, speed in max_lateral_speed.items()
                              if speed >= CROSSING_MPS]
    result.accumulator = acc
    return result


def _drop_tracks_on_ignored(kept, ignored, tracks, gate_m):
    """Tracks within the gate of an ignored truth and nearer to it than to any kept one."""
    if not ignored or not tracks:
        return tracks

    def nearest(track, objects):
        return min((math.hypot(track.longitudinal_m - o.face_xy[0],
                               track.lateral_m - o.face_xy[1]) for o in objects),
                   default=math.inf)
    return [t for t in tracks
            if not (nearest(t, ignored) <= gate_m and nearest(t, ignored) < nearest(t, kept))]


def _frame_matches(acc, frame, truth_ids):
    """{truth id: track id} matched in `frame` (MATCH or SWITCH), from the accumulator's
    correspondence state (`last_match`: frame of each object's latest match, `m`: its
    track)."""
    return {t: int(acc.m[t]) for t in truth_ids if acc.last_match.get(t) == frame}


@dataclass
class Summary:
    name: str
    input_kind: str
    method: str
    row: dict


def summarise(name, input_kind, method, scores):
    """One table row (dict) over one or more SequenceScores."""
    import motmetrics as mm

    mh = mm.metrics.create()
    if len(scores) == 1:
        frame = mh.compute(scores[0].accumulator, metrics=METRICS, name=name)
    else:
        frame = mh.compute_many([s.accumulator for s in scores], metrics=METRICS,
                                names=[str(i) for i in range(len(scores))],
                                generate_overall=True).loc[['OVERALL']]
    values = frame.iloc[0].to_dict()
    errors = [e for s in scores for e in s.velocity_errors]
    delays = [d for s in scores for d in s.confirm_delays_s]
    crossing = [r for s in scores for r in s.crossing_ratios]
    row = {
        'frames': int(values['num_frames']), 'objects': int(values['num_unique_objects']),
        'truth': int(values['num_objects']), 'matches': int(values['num_matches']),
        'MOTA': values['mota'], 'IDF1': values['idf1'],
        'id_sw': int(values['num_switches']), 'frag': int(values['num_fragmentations']),
        'MT': int(values['mostly_tracked']), 'ML': int(values['mostly_lost']),
        'FN': int(values['num_misses']), 'FP': int(values['num_false_positives']),
        'FP/match': values['num_false_positives'] / max(values['num_matches'], 1),
        'false_tracks': sum(s.false_tracks for s in scores),
        'confirm_median_s': float(np.median(delays)) if delays else math.nan,
        'confirm_mean_s': float(np.mean(delays)) if delays else math.nan,
        'crossing': len(crossing),
        'crossing_MT': sum(r >= MOSTLY_TRACKED for r in crossing),
    }
    row.update(velocity_summary(errors))
    return Summary(name, input_kind, method, row)


def velocity_summary(errors):
    """RMSE (longitudinal, lateral) and the share of tracks with RMS error < 2 m/s."""
    if not errors:
        return {'vx_rmse': math.nan, 'vy_rmse': math.nan, 'good_tracks': math.nan}
    array = np.array([(dx, dy) for dx, dy, _ in errors])
    per_track = {}
    for dx, dy, track_id in errors:
        per_track.setdefault(track_id, []).append(dx * dx + dy * dy)
    rms = np.sqrt([np.mean(v) for v in per_track.values()])
    return {'vx_rmse': float(np.sqrt(np.mean(array[:, 0] ** 2))),
            'vy_rmse': float(np.sqrt(np.mean(array[:, 1] ** 2))),
            'good_tracks': float(np.mean(rms < GOOD_VELOCITY_RMS_MPS))}


def ranging_setup():
    """(CameraMount, RangingConfig) of the ranging node's parameter file."""
    from safedrive_ranging.settings import from_values, load_params_file
    return from_values(load_params_file())


def evaluate(folder, names=None, methods=('kalman', 'euclidean'), inputs=INPUTS,
             config=None, period_s=PERIOD_S, tracks_writer=None, setup=None):
    """list[Summary]: per sequence, input and method, then the totals (name 'all')."""
    from dataclasses import replace

    from safedrive_tracker.core import TrackerConfig

    mount, ranging_config = setup or ranging_setup()
    config = config or TrackerConfig()
    sequences = [load_sequence(s, mount, ranging_config.max_range_m, period_s)
                 for s in tracking_sequences(folder, names)]
    summaries = []
    for input_kind in inputs:
        per_input = [(data, measurements(data, input_kind, ranging_config))
                     for data in sequences]
        for method in methods:
            scores = []
            for data, frames in per_input:
                tracker = make_tracker(replace(config, method=method))
                configure_field_of_view(tracker, data, ranging_config)
                estimates = run(tracker, frames, period_s)
                if tracks_writer is not None:
                    tracks_writer(data.name, input_kind, method, estimates)
                scores.append(score(data, estimates, period_s))
                summaries.append(summarise(data.name, input_kind, method, scores[-1:]))
            summaries.append(summarise('all', input_kind, method, scores))
    return summaries


def configure_field_of_view(tracker, data, ranging_config):
    """Give the tracker the sequence's camera view, when this tracker version takes one."""
    setter = getattr(tracker, 'set_field_of_view', None)
    if setter is None:
        return
    from safedrive_common.field_of_view import FieldOfView

    camera = data.camera
    setter(FieldOfView.from_projection(
        camera.P, camera.image_size[0], camera.center_vehicle[:2],
        max_range_m=ranging_config.max_range_m))


TRACK_COLUMNS = ('sequence', 'input', 'method', 'frame', 'track_id', 'class', 'state',
                 'longitudinal_m', 'lateral_m', 'velocity_longitudinal_mps',
                 'velocity_lateral_mps', 'velocity_longitudinal_std_mps',
                 'velocity_lateral_std_mps', 'longitudinal_std_m', 'lateral_std_m')


def csv_tracks_writer(stream):
    """A tracks_writer for `evaluate` writing every published track per frame as CSV."""
    import csv

    writer = csv.writer(stream)
    writer.writerow(TRACK_COLUMNS)

    def write(sequence, input_kind, method, estimates_per_frame):
        for frame, estimates in enumerate(estimates_per_frame):
            for e in estimates:
                if e.state == STATE_TENTATIVE:
                    continue
                writer.writerow([
                    sequence, input_kind, method, frame, e.id, e.class_name, e.state,
                    f'{e.longitudinal_m:.3f}', f'{e.lateral_m:.3f}',
                    f'{e.velocity_longitudinal_mps:.3f}', f'{e.velocity_lateral_mps:.3f}',
                    f'{e.velocity_longitudinal_std_mps:.3f}',
                    f'{e.velocity_lateral_std_mps:.3f}',
                    f'{getattr(e, "longitudinal_std_m", math.nan):.3f}',
                    f'{getattr(e, "lateral_std_m", math.nan):.3f}'])
    return write


COLUMNS = ('sequence', 'input', 'method', 'frames', 'objects', 'MOTA', 'IDF1', 'id_sw',
           'frag', 'MT', 'ML', 'FP', 'FP/match', 'false_tracks', 'confirm_median_s',
           'confirm_mean_s', 'vx_rmse', 'vy_rmse', 'good_tracks', 'crossing', 'crossing_MT')


def table_rows(summaries):
    rows = []
    for s in summaries:
        r = s.row
        rows.append((s.name, s.input_kind, s.method, r['frames'], r['objects'],
                     f'{r["MOTA"]:.3f}', f'{r["IDF1"]:.3f}', r['id_sw'], r['frag'], r['MT'],
                     r['ML'], r['FP'], f'{r["FP/match"]:.3f}', r['false_tracks'],
                     f'{r["confirm_median_s"]:.2f}', f'{r["confirm_mean_s"]:.2f}',
                     f'{r["vx_rmse"]:.2f}', f'{r["vy_rmse"]:.2f}', f'{r["good_tracks"]:.2f}',
                     r['crossing'], r['crossing_MT']))
    return rows


LEGEND = (
    "truth: the labels' near-face points; ranged: the label boxes through the ranging "
    'core. MOTA/IDF1/id_sw/frag/MT/ML/FP: motmetrics, 2 m ground-plane gate, published '
    '(confirmed + coasting) tracks; false_tracks: published ids never matched; '
    'confirm_*_s: first frame of an object to its first match; vx/vy_rmse: relative '
    'velocity error on CONFIRMED matches against box centres differenced over 0.5 s [m/s]; '
    'good_tracks: share of tracks with RMS velocity error < 2 m/s; crossing: objects with '
    f'|lateral velocity| >= {CROSSING_MPS:g} m/s, crossing_MT: of them mostly tracked. '
    'No ego motion in KITTI tracking: velocities are relative to the camera.')
