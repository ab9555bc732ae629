# SPDX-License-Identifier: Apache-2.0
"""Scoring a tracker against scenario ground truth (CLEAR-MOT-style counts).

Per frame, each truth object is matched to at most one published track (tentative tracks
are not published results, so they do not count): a correspondence from the previous
frame is kept while it stays within the gate, the rest are matched by the Hungarian
method on the Euclidean distance. The gate is 1 m + 10% of the range, wider than the
ranging noise (5% at 50 m) so that a track sitting on its object always matches.
- TP / FN / FP: matched seen truth, unmatched seen truth, unmatched tracks. A track on an
  occluded or out-of-view object is neither (the object is there, just not seen).
- id switch: a truth object matched to another track id than the last time.
- fragmentation: a truth object tracked again after having lost its track.
- MOTA = 1 - (FN + FP + id switches) / visible truth.
- velocity RMSE over TP pairs whose track is older than its first frame.
"""
from dataclasses import dataclass, field
import math

import numpy as np
from safedrive_tracker.core import STATE_TENTATIVE
from scipy.optimize import linear_sum_assignment

GATE_BASE_M = 1.0
GATE_PER_RANGE = 0.1


@dataclass
class Score:
    """Counts for one tracker on one or more scenario runs (add runs with `+`)."""

    truth: int = 0
    true_positives: int = 0
    misses: int = 0
    false_positives: int = 0
    id_switches: int = 0
    fragmentations: int = 0
    objects: int = 0          # truth objects seen in the runs
    track_ids: int = 0        # distinct track ids the truth objects were matched to
    velocity_errors: list = field(default_factory=list)   # (dvx, dvy) per TP pair

    def __add__(self, other):
        return Score(*(getattr(self, n) + getattr(other, n) for n in (
            'truth', 'true_positives', 'misses', 'false_positives', 'id_switches',
            'fragmentations', 'objects', 'track_ids', 'velocity_errors')))

    @property
    def mota(self):
        if self.truth == 0:
            return float('nan')
        return 1.0 - (self.misses + self.false_positives + self.id_switches) / self.truth

    def velocity_rmse_mps(self):
        """(longitudinal, lateral) RMSE of the relative velocity over TP pairs [m/s]."""
        if not self.velocity_errors:
            return float('nan'), float('nan')
        errors = np.array(self.velocity_errors)
        return tuple(float(v) for v in np.sqrt(np.mean(errors ** 2, axis=0)))


def published(estimates):
    return [e for e in estimates if e.state != STATE_TENTATIVE]


def run_tracker(tracker, scenario, measurements, start_stamp_s=0.0):
    """Feed a scenario's measurements through `tracker`; list of estimates per frame."""
    tracker.reset()
    return [tracker.update(start_stamp_s + frame.t_s, frame_measurements, frame.ego_speed_mps)
            for frame, frame_measurements in zip(scenario.frames, measurements)]


def score(scenario, estimates_per_frame, in_view=None):
    """Score of one run: the scenario's truth against the tracker's output per frame.

    Truth counts as seen when visible and, given `in_view` (e.g. NoiseModel.in_view),
    inside the sensor's view; unseen truth is neither missed nor a false positive's cause.
    """
    result = Score()
    last_track = {}           # truth id -> track id of its last match
    was_tracked = {}          # truth id -> matched in the previous frame
    ids_of = {}               # truth id -> set of track ids it was matched to
    for frame, estimates in zip(scenario.frames, estimates_per_frame):
        tracks = published(estimates)
        pairs = _match(frame.objects, tracks, last_track)
        matched_truth = {t for t, _ in pairs}
        matched_tracks = {k for _, k in pairs}
        seen = [o.visible and (in_view is None or in_view(o)) for o in frame.objects]
        for t_index, k_index in pairs:
            truth, track = frame.objects[t_index], tracks[k_index]
            previous = last_track.get(truth.track_id)
            if previous is not None and previous != track.id:
                result.id_switches += 1
            if previous is not None and not was_tracked.get(truth.track_id, False):
                result.fragmentations += 1
            last_track[truth.track_id] = track.id
            ids_of.setdefault(truth.track_id, set()).add(track.id)
            if seen[t_index]:
                result.true_positives += 1
                if track.age_frames >= 1:
                    result.velocity_errors.append(
                        (track.velocity_longitudinal_mps - truth.velocity_longitudinal_mps,
                         track.velocity_lateral_mps - truth.velocity_lateral_mps))
        for t_index, truth in enumerate(frame.objects):
            was_tracked[truth.track_id] = t_index in matched_truth
            if seen[t_index]:
                result.truth += 1
                if t_index not in matched_truth:
                    result.misses += 1
        result.false_positives += len(tracks) - len(matched_tracks)
    result.objects = len({o.track_id for f in scenario.frames for o in f.objects})
    result.track_ids = sum(len(ids) for ids in ids_of.values())
    return result


def _gate_m(truth):
    return GATE_BASE_M + GATE_PER_RANGE * math.hypot(truth.longitudinal_m, truth.lateral_m)


def _distance(truth, track):
    return math.hypot(truth.longitudinal_m - track.longitudinal_m,
                      truth.lateral_m - track.lateral_m)


def _match(truths, tracks, last_track):
    """(truth index, track index) pairs; previous correspondences kept while in the gate."""
    pairs = []
    index_of_id = {track.id: k for k, track in enumerate(tracks)}
    for t_index, truth in enumerate(truths):
        k_index = index_of_id.get(last_track.get(truth.track_id))
        if k_index is not None and _distance(truth, tracks[k_index]) <= _gate_m(truth):
            pairs.append((t_index, k_index))
    free_truth = [t for t in range(len(truths)) if t not in {p[0] for p in pairs}]
    free_tracks = [k for k in range(len(tracks)) if k not in {p[1] for p in pairs}]
    if free_truth and free_tracks:
        cost = np.array([[_distance(truths[t], tracks[k]) for k in free_tracks]
                         for t in free_truth])
        gates = np.array([_gate_m(truths[t]) for t in free_truth])[:, None]
        cost = np.where(cost <= gates, cost, 1e9)
        for r, c in zip(*linear_sum_assignment(cost)):
            if cost[r, c] < 1e9:
                pairs.append((free_truth[r], free_tracks[c]))
    return pairs


def compare(scenario_builders, methods=('euclidean', 'kalman'), seeds=range(20),
            noise=None, config=None):
    """{(scenario name, method): Score summed over seeds}; same measurements per method."""
    from dataclasses import replace

    from safedrive_common.scenarios import measure, NoiseModel
    from safedrive_tracker.core import make_tracker, TrackerConfig

    noise = noise or NoiseModel()
    config = config or TrackerConfig()
    results = {}
    for name, build in scenario_builders.items():
        scenario = build()
        runs = [measure(scenario, noise, np.random.default_rng(seed)) for seed in seeds]
        for method in methods:
            tracker = make_tracker(replace(config, method=method))
            total = Score()
            for measurements in runs:
                estimates = run_tracker(tracker, scenario, measurements)
                total = total + score(scenario, estimates, noise.in_view)
            results[name, method] = total
    return results
