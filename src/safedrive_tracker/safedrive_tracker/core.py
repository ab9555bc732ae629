# SPDX-License-Identifier: Apache-2.0
"""Tracker core: configuration, the per-track output and what both methods share.

Two methods, chosen by TrackerConfig.method:
- 'kalman' (default, kalman.py): constant-velocity Kalman filter per track, Hungarian
  assignment on a gated Mahalanobis cost, class-consistent, tentative/confirmed/coasting;
- 'euclidean' (euclidean.py): the paper's, a detection joins the first stored object
  within 6 m longitudinally and 1 m laterally; velocities are frame differences.

Both take time steps from the stamps they are given. A stamp going backwards (bag loop,
restart) or jumping far forward resets the tracker and reports it through `log`.
Measurements are safedrive_common.scenarios.Measurement; pure numpy/scipy, no rclpy.
"""
from dataclasses import dataclass, fields
import math

import numpy as np

from safedrive_common.kitti import CAMERA_TO_BUMPER_M
from safedrive_common.ranging_noise import FACE_WIDTH_SHARE, LATERAL_STD_FLOOR_M
from safedrive_common.scenarios import (
    Measurement, STATUS_CUT_OFF_BOTTOM, STATUS_OK, STATUS_TRUNCATED_SIDE)

# Same values as safedrive_msgs/Track STATE_* (checked by a test).
STATE_TENTATIVE = 0
STATE_CONFIRMED = 1
STATE_COASTING = 2

METHODS = ('kalman', 'euclidean')


@dataclass
class TrackerConfig:
    """All tracker settings; the node's parameters have the same names."""

    method: str = 'kalman'
    # euclidean: a stored object missed this many consecutive frames (stamps, not calls)
    # is purged. 0 means 3, the paper's.
    max_missed_frames: int = 0
    # A stamp gap longer than this resets the tracker (paused bag, dropped stream) [s].
    max_time_gap_s: float = 1.0
    # Measurement noise where ranging reports none (Measurement.*_std_m NaN):
    # sigma_long = hypot(k * d^2, f * d), at least a minimum. k * d^2 is the error of a
    # fixed box-bottom error on the road plane (k = 0.001 /m: 1% at 10 m, 5% at 50 m);
    # f * d the box jitter of a real detector, which scales with the box (f = 0.025). The
    # minimum is the jitter of near boxes on real data: on the lead car of KITTI 0052
    # (4.5-6.2 m, detector at 640x192) the range scatters 0.29 m RMS about a local line
    # while the ego moves, with single jumps of 1.2 m. It governs objects nearer than
    # ~11 m only (hypot(k d^2, f d) = 0.3 m there).
    # Ranging's own sigmas are multiplied by this. 1 (taken as they are) was best of
    # 1 / 1.5 / 2 on the even KITTI tracking sequences, although ranging's normalised
    # errors have an RMS of ~1.5 there: its tail is heavy, not its core wide.
    reported_std_scale: float = 1.0
    longitudinal_std_per_m2: float = 0.001
    longitudinal_std_fraction: float = 0.025
    longitudinal_std_min_m: float = 0.3
    lateral_std_near_m: float = 0.1
    lateral_std_far_m: float = 0.2
    # euclidean (the paper's thresholds)
    euclidean_longitudinal_gate_m: float = 6.0
    euclidean_lateral_gate_m: float = 1.0
    # kalman lifecycle, all by time (stamps), never by the number of calls. Confirmed:
    # updated at this many distinct stamps spanning at least confirmation_time_s (at
    # 10 Hz: the second frame; a repeated message never confirms).
    confirmation_updates: int = 2
    confirmation_time_s: float = 0.05
    # Deleted when not updated for longer than this: confirmed (outlives a 5-frame
    # occlusion plus one miss at 10 Hz; 0.6 beat 0.8 on the even KITTI tracking sequences:
    # fewer tracks coasting on after their object was fully occluded) / tentative
    # (survives one missed 10 Hz frame).
    max_coast_s: float = 0.6
    tentative_max_coast_s: float = 0.15
    # Tracks predicted beyond this longitudinal distance are deleted: ranging marks
    # objects there BEYOND_MAX_RANGE, so no update can come (= ranging's max_range_m).
    max_range_m: float = 80.0
    # Mahalanobis gate: chi-square, 2 dof, 99.9 %. The 99 % bound (9.21) lost tracks at
    # the onset and end of hard braking, where the constant-velocity model lags.
    gate_chi2: float = 13.82
    # Second round for confirmed tracks left without a detection, on the detections left
    # over (chi-square 2 dof, 1 - 2e-9, 6.3 sigma): a one-frame detector outlier must not
    # split a track (seen on the lead car of KITTI drive 0052).
    second_chance_gate_chi2: float = 40.0
    # Cost added when a detection shows another face of the object than the track's last
    # one (the state is the object's centre; each face is a fixed offset from it).
    face_change_cost: float = 2.0
    # Process noise: white acceleration of the relative motion. Longitudinal: it holds the
    # object's and the ego car's accelerations together (hard braking is 6-9 m/s^2);
    # lateral: lane changes and walkers starting or stopping (1-2 m/s^2).
    acceleration_std_longitudinal_mps2: float = 5.0
    acceleration_std_lateral_mps2: float = 2.0
    # The ego's yaw acceleration (the tracker gets no yaw rate): it moves an object at
    # range r across the line of sight at r * alpha. Entering or leaving a turn changes
    # the yaw rate by ~0.3 rad/s within 1 s.
    yaw_acceleration_std_radps2: float = 0.3
    # A new track's velocity is unknown: +-40 m/s along (oncoming traffic, both cars at
    # 72 km/h) and +-15 m/s across (crossing an intersection at 54 km/h) at 2 sigma. The
    # longitudinal value was chosen from 10 / 15 / 20 on the even KITTI tracking sequences
    # (0000-0010), README.
    initial_velocity_std_longitudinal_mps: float = 20.0
    initial_velocity_std_lateral_mps: float = 7.5
    # kalman: the reported velocity std is scaled by sqrt(mean NIS / dof) over this many
    # latest updates of the track, when that is above 1 (innovations larger than the
    # noise model expects: heavy-tailed box jitter, a track that hopped between nearby
    # objects). 5 updates = 0.5 s at 10 Hz. 0 disables.
    consistency_window_updates: int = 5
    # Input bounds. An ego speed that is not finite or faster than this is not used (no
    # absolute velocities): 70 m/s = 252 km/h, above any road car's top speed.
    max_ego_speed_mps: float = 70.0
    # At most this many usable objects per message (the nearest); more are dropped with a
    # log line. A camera frame holds a few dozen road users; 200 bounds the cost.
    max_objects_per_message: int = 200
    # Two detections of the same class nearer to each other than this share of the class
    # width are one object seen twice (two objects cannot overlap): one is kept.
    duplicate_width_fraction: float = 0.25

    def missed_frames_limit(self):
        """euclidean: consecutive missed frames after which a stored object is purged."""
        return self.max_missed_frames if self.max_missed_frames > 0 else 3

    def validate(self):
        """Raise ValueError naming the first setting that cannot work."""
        if self.method not in METHODS:
            raise ValueError(f'method must be one of {METHODS}, got {self.method!r}')
        for item in fields(self):
            value = getattr(self, item.name)
            if item.name == 'method':
                continue
            if (isinstance(value, bool) or not isinstance(value, (int, float))
                    or not math.isfinite(value)):
                raise ValueError(f'{item.name} must be a finite number, got {value!r}')
            if value < 0:
                raise ValueError(f'{item.name} must be >= 0, got {value!r}')
        for name in ('max_time_gap_s', 'gate_chi2', 'reported_std_scale',
                     'second_chance_gate_chi2',
                     'confirmation_updates', 'max_coast_s', 'tentative_max_coast_s',
                     'max_range_m', 'euclidean_longitudinal_gate_m',
                     'euclidean_lateral_gate_m', 'lateral_std_near_m', 'lateral_std_far_m',
                     'max_ego_speed_mps', 'max_objects_per_message'):
            if getattr(self, name) <= 0:
                raise ValueError(f'{name} must be > 0, got {getattr(self, name)!r}')
        return self


# Typical size of each class: (length, width, length std) [m]. Approximate means and
# spreads of the KITTI object training set (general knowledge of the dataset, widths as
# safedrive_ranging's class priors), not fitted to the sequences the evaluation uses.
CLASS_SIZE_M = {
    'Car': (3.9, 1.63, 0.4), 'Van': (5.1, 1.90, 0.6), 'Truck': (10.0, 2.59, 3.0),
    'Tram': (16.0, 2.54, 3.0), 'Misc': (3.6, 1.51, 1.6), 'Pedestrian': (0.8, 0.66, 0.2),
    'Person_sitting': (0.8, 0.59, 0.2), 'Cyclist': (1.8, 0.60, 0.2),
}
UNKNOWN_CLASS_SIZE_M = (3.0, 1.5, 1.5)


def class_size(class_name):
    """(length, width, length std) [m] of a class; a generic object for unknown names."""
    return CLASS_SIZE_M.get(class_name, UNKNOWN_CLASS_SIZE_M)


@dataclass
class TrackEstimate:
    """One track after one frame; field names as in safedrive_msgs/Track."""

    id: int
    class_name: str
    state: int
    longitudinal_m: float
    lateral_m: float
    velocity_longitudinal_mps: float
    velocity_lateral_mps: float
    position_std_m: float
    velocity_longitudinal_std_mps: float
    velocity_lateral_std_mps: float
    absolute_velocity_valid: bool
    absolute_velocity_longitudinal_mps: float
    absolute_velocity_lateral_mps: float
    age_frames: int
    missed_frames: int
    last_measurement: Measurement
    longitudinal_std_m: float = math.nan
    lateral_std_m: float = math.nan
    # 4x4 covariance of (x, y, vx, vy), row-major, of the published point and velocity
    covariance: tuple = (math.nan,) * 16
    length_m: float = math.nan
    width_m: float = math.nan


def measurement_std(config, longitudinal_m, lateral_m):
    """1-sigma (longitudinal, lateral) noise model for measurements at these positions [m]
    (used where ranging reports no sigma)."""
    distance = np.hypot(longitudinal_m, lateral_m)
    sigma_long = np.maximum(np.hypot(config.longitudinal_std_per_m2 * distance * distance,
                                     config.longitudinal_std_fraction * distance),
                            config.longitudinal_std_min_m)
    sigma_lat = np.interp(distance, [10.0, 50.0],
                          [config.lateral_std_near_m, config.lateral_std_far_m])
    return sigma_long, sigma_lat


# The least lateral error ranging reports across the line of sight (its floor and where
# on the near face the centre lies: safedrive_common.ranging_noise). The tracker used
# 0.05 m here, which made it over-confident across the line of sight whenever its bearing
# put the depth part above the reported lateral sigma: a cyclist crossing 15-30 m ahead at
# a 27 deg bearing (danger suite, lateral noise drawn apart from range noise) split into
# 3.4 tracks per run.
def ranging_floor_std_m(class_name):
    """Least lateral sigma ranging gives an object of this class beside its depth part [m]."""
    return math.hypot(LATERAL_STD_FLOOR_M, FACE_WIDTH_SHARE * class_size(class_name)[1])


def measurement_noise(config, measurements, camera_xy_m=(-CAMERA_TO_BUMPER_M, 0.0)):
    """(M, 2) 1-sigma noise and (M,) x-y covariance of the measurements.

    Where ranging reports sigmas they are used, and its longitudinal error is one of
    depth: it moves the point along the line of sight from the camera, so x and y errors
    are correlated (cov = sigma_x^2 * tan(bearing); ranging's lateral sigma holds the
    tan(bearing) * sigma_x part). Without sigmas, the model's, uncorrelated.
    """
    z = np.array([[m.longitudinal_m, m.lateral_m] for m in measurements]).reshape(-1, 2)
    model = np.column_stack(measurement_std(config, z[:, 0], z[:, 1])).reshape(-1, 2)
    reported = np.array([[m.longitudinal_std_m, m.lateral_std_m] for m in measurements],
                        float).reshape(-1, 2)
    reported[~(reported > 0.0)] = np.nan           # 0 (a message's default) is unknown too
    std = np.where(np.isfinite(reported), reported * config.reported_std_scale, model)
    both = np.all(np.isfinite(reported), axis=1)
    with np.errstate(divide='ignore', invalid='ignore'):
        tan_bearing = (z[:, 1] - camera_xy_m[1]) / (z[:, 0] - camera_xy_m[0])
    tan_bearing = np.where(both & np.isfinite(tan_bearing), tan_bearing, 0.0)
    # The lateral variance holds the depth part (ranging builds its lateral sigma as
    # hypot(tan(bearing) sigma_x, box edge, face, floor)); where a reported one is
    # smaller (the tracker's bearing is the near face's, ranging's the box centre's; or a
    # producer that draws lateral errors apart from range errors), it is raised to the
    # depth part plus the least error ranging ever reports across the line of sight: its
    # floor and where on the near face the centre is (ranging_floor_std_m).
    residual = np.array([ranging_floor_std_m(m.class_name) for m in measurements]
                        ).reshape(-1)
    covariance = std[:, 0] ** 2 * tan_bearing
    std[:, 1] = np.where(both, np.sqrt(np.maximum(
        std[:, 1] ** 2, (tan_bearing * std[:, 0]) ** 2 + residual ** 2)), std[:, 1])
    limit = 0.999 * std[:, 0] * std[:, 1]
    return std, np.clip(covariance, -limit, limit)


class TrackerBase:
    """Stamp bookkeeping and ids; subclasses implement `_step`."""

    def __init__(self, config, log=None):
        self.config = config.validate()
        self.log = log or (lambda message: None)
        self._next_id = 1          # ids are never reused while the tracker object lives
        self._last_stamp_s = None
        self.resets = 0
        self._problems = {}        # kind of input problem -> times seen (log rate limit)
        self._clear()

    def reset(self):
        """Forget all tracks (ids keep counting up, so an old id never comes back)."""
        self._last_stamp_s = None
        self._clear()

    def update(self, stamp_s, measurements, ego_speed_mps=None):
        """Advance to `stamp_s` [s], associate `measurements`, return list[TrackEstimate].

        A call with the stamp of the previous one adds detections to the same frame: no
        track coasts, none counts an update twice. The ego speed is used only when
        finite and plausible (|v| <= max_ego_speed_mps); else no absolute velocities.
        """
        stamp_s = float(stamp_s)
        if not math.isfinite(stamp_s):
            raise ValueError(f'stamp {stamp_s} is not finite')
        dt = 0.0 if self._last_stamp_s is None else stamp_s - self._last_stamp_s
        new_stamp = self._last_stamp_s is None or dt > 0.0
        if dt < 0.0 or dt > self.config.max_time_gap_s:
            what = 'went back' if dt < 0.0 else 'jumped forward'
            self.log(f'stamp {what} by {abs(dt):.3f} s: resetting the tracker')
            self.resets += 1
            self.reset()
            dt, new_stamp = 0.0, True
        self._last_stamp_s = stamp_s
        usable = suppress_duplicates(
            self._bounded([m for m in measurements if usable_measurement(m)]), self.config)
        return self._step(dt, stamp_s, usable, self._plausible_ego_speed(ego_speed_mps),
                          new_stamp)

    def _plausible_ego_speed(self, ego_speed_mps):
        if ego_speed_mps is None:
            return None
        speed = float(ego_speed_mps)
        if math.isfinite(speed) and abs(speed) <= self.config.max_ego_speed_mps:
            return speed
        self._log_counted('ego_speed', f'ego speed {speed} m/s is not finite or above '
                          f'max_ego_speed_mps={self.config.max_ego_speed_mps}: no absolute '
                          'velocities in this frame')
        return None

    def _bounded(self, measurements):
        limit = int(self.config.max_objects_per_message)
        if len(measurements) <= limit:
            return measurements
        self._log_counted('too_many', f'{len(measurements)} usable objects in one message: '
                          f'tracking the {limit} nearest (max_objects_per_message)')
        order = np.argsort([math.hypot(m.longitudinal_m, m.lateral_m) for m in measurements],
                           kind='stable')
        return [measurements[i] for i in order[:limit]]

    def _log_counted(self, kind, text):
        """Log the first of a kind of problem, then every 100th (a stream of bad input
        must not flood the log)."""
        count = self._problems.get(kind, 0)
        self._problems[kind] = count + 1
        if count % 100 == 0:
            self.log(text + (f' ({count + 1} times so far)' if count else ''))

    def _new_id(self):
        track_id = self._next_id
        self._next_id += 1
        return track_id

    def _clear(self):
        raise NotImplementedError

    def _step(self, dt, stamp_s, measurements, ego_speed_mps, new_stamp):
        raise NotImplementedError


def usable_measurement(measurement):
    """OK, TRUNCATED_SIDE and CUT_OFF_BOTTOM are used; the rest never.

    ABOVE_HORIZON and INVALID_BOX carry no ground point; BEYOND_MAX_RANGE carries one whose
    error (k * d^2, over 6 m at 80 m) is too large to associate by.
    """
    return (measurement.status in (STATUS_OK, STATUS_CUT_OFF_BOTTOM, STATUS_TRUNCATED_SIDE)
            and math.isfinite(measurement.longitudinal_m)
            and math.isfinite(measurement.lateral_m))


def is_upper_bound(measurement):
    """A CUT_OFF_BOTTOM range without a reported sigma is the road cue at the image's
    bottom row: an upper bound (older ranging, the scenarios). With a sigma, ranging has
    measured it from size cues: an ordinary measurement."""
    return (measurement.status == STATUS_CUT_OFF_BOTTOM
            and not measurement.longitudinal_std_m > 0.0)


def suppress_duplicates(measurements, config):
    """Drop detections of an object already in the list (same class, nearer than
    duplicate_width_fraction of the class width): a detector's double box or a repeated
    object must not become two tracks. The first of each group is kept."""
    if len(measurements) < 2 or config.duplicate_width_fraction <= 0.0:
        return measurements
    from scipy.spatial import cKDTree

    z = np.array([[m.longitudinal_m, m.lateral_m] for m in measurements])
    limit = np.array([class_size(m.class_name)[1] for m in measurements]
                     ) * config.duplicate_width_fraction
    # Candidate pairs from a k-d tree: O(M log M), no M x M matrix.
    pairs = cKDTree(z).query_pairs(float(limit.max()), output_type='ndarray')
    keep = np.ones(len(measurements), bool)
    for i, j in pairs[np.argsort(pairs[:, 1], kind='stable')]:
        if (measurements[i].class_name == measurements[j].class_name
                and math.hypot(*(z[i] - z[j])) < min(limit[i], limit[j])):
            keep[max(i, j)] = False
    return [m for m, k in zip(measurements, keep) if k]


def make_tracker(config=None, log=None):
    """The tracker `config.method` names (default: kalman)."""
    config = (config or TrackerConfig()).validate()
    if config.method == 'euclidean':
        from safedrive_tracker.euclidean import EuclideanTracker
        return EuclideanTracker(config, log)
    from safedrive_tracker.kalman import KalmanTracker
    return KalmanTracker(config, log)
