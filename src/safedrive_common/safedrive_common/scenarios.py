# SPDX-License-Identifier: Apache-2.0
"""Synthetic driving scenarios with ground truth, and noisy monocular measurements of them.

One generator for the tracker evaluation and the danger suite. A scenario is a set of
actors and an ego car, each moving straight with piecewise constant acceleration in
absolute road coordinates; `simulate` samples them at 10 Hz into frames of ground truth
relative to the ego car, in the vehicle frame (REP 103: x forward, y left, origin on the
road below the middle of the front bumper). `measure` turns the truth into what the ranging
node would publish: visible objects only, noise growing with distance, random misses.

A new scenario is a few lines:

    lead = Actor(1, 'Car', x=Axis(30.0, 13.9, accelerations=((2.0, -6.0),)),
                 y=Axis(0.0))
    scenario = simulate('lead brakes', [lead], ego=Axis(0.0, 13.9), duration_s=6.0)
    measurements = measure(scenario, NoiseModel(), np.random.default_rng(0))

Pure numpy: no rclpy here.
"""
from dataclasses import dataclass, field
import math

import numpy as np

# Same values as safedrive_msgs/RangedObject STATUS_* (checked by a test).
STATUS_OK = 0
STATUS_ABOVE_HORIZON = 1
STATUS_CUT_OFF_BOTTOM = 2
STATUS_BEYOND_MAX_RANGE = 3
STATUS_INVALID_BOX = 4
STATUS_TRUNCATED_SIDE = 5

# Half widths used to decide whether the ego car touches an actor [m]. Ego: the KITTI car,
# a VW Passat B6, 1.82 m wide. Actors: typical widths of the class.
EGO_HALF_WIDTH_M = 0.91
HALF_WIDTH_M = {'Car': 0.9, 'Van': 1.0, 'Truck': 1.25, 'Tram': 1.3, 'Misc': 0.5,
                'Pedestrian': 0.3, 'Cyclist': 0.4}

DEFAULT_RATE_HZ = 10.0  # KITTI camera rate (nominal)


@dataclass
class ObjectTruth:
    """An actor at one instant, relative to the ego car (vehicle frame, origin at bumper)."""

    track_id: int
    class_name: str
    longitudinal_m: float
    lateral_m: float
    velocity_longitudinal_mps: float   # relative: actor minus ego; negative = closing in
    velocity_lateral_mps: float
    visible: bool = True               # False while occluded


@dataclass
class Frame:
    t_s: float
    ego_speed_mps: float
    objects: list = field(default_factory=list)   # list[ObjectTruth]


@dataclass
class Scenario:
    name: str
    frames: list                        # list[Frame], evenly spaced
    collision: bool = False
    events: dict = field(default_factory=dict)   # named times [s], e.g. 'brake_start_s'
    description: str = ''


@dataclass
class Measurement:
    """One ranged object of one frame: what the tracker consumes.

    Produced by `measure` here and by the tracker node from a RangedObject message.
    """

    class_name: str
    longitudinal_m: float
    lateral_m: float
    status: int = STATUS_OK
    # 1-sigma uncertainties [m] as ranging reports them; NaN: unknown (consumer's floor).
    longitudinal_std_m: float = math.nan
    lateral_std_m: float = math.nan
    width_m: float = math.nan  # [m] NaN: unknown (class prior)
    truth_id: int = 0        # simulator only: track_id of the actor measured (0 = unknown)
    source: object = None    # anything the producer wants back (e.g. the RangedObject msg)


@dataclass
class Axis:
    """Straight 1-D motion with piecewise constant acceleration.

    `accelerations` holds (start_s, acceleration_mps2) pairs: each acceleration holds from
    its start until the next one; before the first, the acceleration is 0. With
    `stop_at_zero` the speed never crosses zero inside one phase (a braking car stops and
    stays stopped until the next phase; it does not reverse); a phase that starts at rest
    moves the way its acceleration points.
    """

    position_m: float
    speed_mps: float = 0.0
    accelerations: tuple = ()
    stop_at_zero: bool = True

    def _pieces(self, end_s):
        """(start_s, position_m, speed_mps, acceleration_mps2) pieces covering [0, end_s]."""
        phases = sorted((float(t), float(a)) for t, a in self.accelerations if t < end_s)
        starts = [0.0] + [t for t, _ in phases if t > 0.0]
        accels = [0.0] + [a for t, a in phases if t > 0.0]
        for t, a in phases:       # a phase starting at or before 0 sets the initial accel
            if t <= 0.0:
                accels[0] = a
        pieces = []
        x, v = float(self.position_m), float(self.speed_mps)
        for i, (t0, a) in enumerate(zip(starts, accels)):
            t1 = starts[i + 1] if i + 1 < len(starts) else end_s
            pieces.append((t0, x, v, a))
            duration = t1 - t0
            if self.stop_at_zero and a * v < 0.0 and -v / a < duration:
                t_stop = t0 - v / a           # speed reaches zero inside this phase
                x += -v * v / (2.0 * a)
                v = 0.0
                pieces.append((t_stop, x, 0.0, 0.0))
            else:
                x += v * duration + 0.5 * a * duration * duration
                v += a * duration
        return pieces

    def sample(self, times_s):
        """Positions and speeds at `times_s` (array, seconds from 0)."""
        times = np.asarray(times_s, dtype=float)
        pieces = np.array(self._pieces(float(times.max()) + 1.0))
        index = np.searchsorted(pieces[:, 0], times, side='right') - 1
        index = np.clip(index, 0, len(pieces) - 1)
        t0, x0, v0, a = pieces[index].T
        dt = times - t0
        return x0 + v0 * dt + 0.5 * a * dt * dt, v0 + a * dt


@dataclass
class Actor:
    """A road user: absolute longitudinal (`x`) and lateral (`y`) motion.

    Absolute coordinates: x along the ego lane from where the ego bumper is at t = 0,
    y to the left of the ego lane centre; a plain number for x or y is a fixed position.
    `hidden` lists (start_s, end_s) intervals in which the actor is occluded (start
    inclusive, end exclusive).
    """

    track_id: int
    class_name: str
    x: Axis
    y: Axis
    hidden: tuple = ()

    def __post_init__(self):
        if not isinstance(self.x, Axis):
            self.x = Axis(float(self.x))
        if not isinstance(self.y, Axis):
            self.y = Axis(float(self.y), stop_at_zero=False)

    def visible_at(self, t_s):
        return not any(start <= t_s + 1e-9 < end for start, end in self.hidden)


def simulate(name, actors, ego, duration_s, rate_hz=DEFAULT_RATE_HZ, events=None,
             stop_at_impact=True, description=''):
    """Sample actors relative to the ego car (`ego`: Axis of the ego bumper) into a Scenario.

    A collision is the first instant at which an actor's rear reaches the ego bumper
    (relative longitudinal <= 0) while the two overlap laterally; it is found on a 1 ms grid
    and stored as events['impact_s']. With `stop_at_impact` the frames end there.
    """
    if duration_s <= 0.0 or rate_hz <= 0.0:
        raise ValueError('duration_s and rate_hz must be positive')
    events = dict(events or {})
    impact_s = _first_impact(actors, ego, duration_s)
    if impact_s is not None:
        events['impact_s'] = impact_s
    end_s = impact_s if (impact_s is not None and stop_at_impact) else duration_s
    times = np.arange(0.0, end_s + 1e-9, 1.0 / rate_hz)
    ego_x, ego_v = ego.sample(times)
    states = {actor.track_id: (actor.x.sample(times), actor.y.sample(times))
              for actor in actors}
    frames = []
    for i, t in enumerate(times):
        objects = []
        for actor in actors:
            (x, vx), (y, vy) = states[actor.track_id]
            objects.append(ObjectTruth(
                track_id=actor.track_id, class_name=actor.class_name,
                longitudinal_m=float(x[i] - ego_x[i]), lateral_m=float(y[i]),
                velocity_longitudinal_mps=float(vx[i] - ego_v[i]),
                velocity_lateral_mps=float(vy[i]), visible=actor.visible_at(float(t))))
        frames.append(Frame(t_s=float(t), ego_speed_mps=float(ego_v[i]), objects=objects))
    return Scenario(name=name, frames=frames, collision=impact_s is not None, events=events,
                    description=description)


def _first_impact(actors, ego, duration_s, step_s=0.001):
    times = np.arange(0.0, duration_s + 1e-9, step_s)
    ego_x, _ = ego.sample(times)
    first = None
    for actor in actors:
        x, _ = actor.x.sample(times)
        y, _ = actor.y.sample(times)
        reach = EGO_HALF_WIDTH_M + HALF_WIDTH_M.get(actor.class_name, 0.9)
        touching = (x - ego_x <= 0.0) & (np.abs(y) < reach)
        # Only a bumper reaching the actor from behind counts, not an actor already behind.
        if touching.any() and x[0] - ego_x[0] > 0.0:
            t = float(times[np.argmax(touching)])
            first = t if first is None else min(first, t)
    return first


@dataclass(frozen=True)
class BandErrors:
    """Ranging errors as an evaluation measures them, per distance band.

    What `safedrive-eval-ranging` prints per band: longitudinal RMSE, the share of objects
    more than `threshold_m` off, lateral RMSE. NoiseModel.from_band_errors turns it into a
    noise model that reproduces both figures of every band (NoiseModel.band_figures).
    """

    edges_m: tuple                 # band edges [m], e.g. (0, 10, 20, 30, 40, 50)
    longitudinal_rmse_m: tuple     # one per band
    share_over_threshold: tuple    # share of objects more than threshold_m off, per band
    lateral_rmse_m: tuple          # one per band
    threshold_m: float = 2.0
    # Lateral RMSE of the objects within 5 m of the path centre (abs(y) < 5 m), where
    # danger is decided; nan: not measured (lateral_rmse_m applies everywhere).
    lateral_near_path_rmse_m: float = math.nan
    # RMSE of the first band's whole objects (neither cut off by the image bottom nor
    # truncated at its sides); nan: not measured (the band's RMSE applies to all).
    whole_near_rmse_m: float = math.nan
    source: str = ''               # the command and data that measured them


# Label boxes of KITTI tracking sequences 0000-0010 (shared/kitti/tracking/training, every
# labelled object within 50 m, cut-off and truncated ones included) ranged by the ranging
# core before issue 12's fixes: `safedrive-eval-ranging --boxes labels` as quoted in issue
# 12 ("Today, on those sequences"). Lateral: the all-object RMSE (0.70 m) in every band.
# Issue 12 also gives the 0-10 m band's whole objects: 0.5 m RMSE (cut-off and truncated
# ones carry most of that band's error), and the lateral RMSE within abs(y) < 5 m: 0.43 m.
# H1 (issue 12) reports the figures of the improved ranging: drop them in here.
MEASURED_LABEL_BOX_ERRORS = BandErrors(
    edges_m=(0.0, 10.0, 20.0, 30.0, 40.0, 50.0),
    longitudinal_rmse_m=(1.58, 1.29, 2.26, 3.63, 4.81),
    share_over_threshold=(0.19, 0.09, 0.32, 0.53, 0.68),
    lateral_rmse_m=(0.70, 0.70, 0.70, 0.70, 0.70),
    whole_near_rmse_m=0.5,
    lateral_near_path_rmse_m=0.43,
    source='safedrive-eval-ranging --boxes labels, KITTI tracking 0000-0010 (issue 12)')


@dataclass(frozen=True)
class RangingErrors:
    """Ranging errors per distance band as `safedrive-eval-ranging` reports them on
    held-out labels: mean (bias), RMS, robust sigma (1.4826 * MAD) and the share of errors
    beyond 3 robust sigma, longitudinal and (objects within 5 m of the path) lateral.
    NoiseModel.from_ranging_errors turns them into bias + Gaussian core + heavy tail."""

    edges_m: tuple
    longitudinal_bias_m: tuple
    longitudinal_rms_m: tuple
    longitudinal_robust_sigma_m: tuple
    longitudinal_tail_share: tuple
    lateral_rms_m: tuple
    lateral_robust_sigma_m: tuple
    lateral_tail_share: tuple
    lateral_far_from_path_m: float = 0.70   # objects beyond 5 m of the path (issue 12)
    source: str = ''


# H1 (issue 12), the improved ranging on held-out KITTI tracking labels (sequences 0001,
# 0003, 0005, 0007, 0009; every labelled object within 50 m): `safedrive-eval-ranging
# --kitti-tracking ../shared/kitti/tracking/training --sequences 0001 0003 0005 0007 0009`.
# Bias is measured minus true range. Lateral: objects with abs(y) < 5 m; beyond, issue 12's
# all-object 0.70 m. Per-object sigma: 66-75 % of errors within 1 sigma beyond 10 m, so
# ranging's reported sigma is about the robust one.
MEASURED_RANGING_ERRORS = RangingErrors(
    edges_m=(0.0, 10.0, 20.0, 30.0, 40.0, 50.0),
    longitudinal_bias_m=(0.17, -0.40, -0.98, -1.84, -3.08),
    longitudinal_rms_m=(1.35, 1.49, 2.36, 3.51, 5.77),
    longitudinal_robust_sigma_m=(0.93, 1.09, 1.77, 2.51, 3.72),
    longitudinal_tail_share=(0.024, 0.025, 0.029, 0.018, 0.052),
    lateral_rms_m=(0.96, 0.51, 0.51, 0.45, 0.47),
    lateral_robust_sigma_m=(0.53, 0.22, 0.21, 0.18, 0.15),
    lateral_tail_share=(0.04, 0.05, 0.09, 0.12, 0.16),
    source='safedrive-eval-ranging --kitti-tracking ../shared/kitti/tracking/training '
           '--sequences 0001 0003 0005 0007 0009 (held out; issue 12, H1)')

# Most of ranging's per-frame error is a per-object bias (class size prior, the object's
# own height), not white noise (H1). The split is not measured: an assumption. Drawn once
# per object and run: a relative range error (a wrong size prior scales range and range
# rate alike, so it leaves the TTC alone) whose sigma is sqrt(share) times the smallest
# sigma / range of the bands beyond 10 m, and a lateral offset of sqrt(share) times the
# smallest lateral sigma; the rest of each band's variance is white per frame.
OBJECT_BIAS_VARIANCE_SHARE = 0.7


def tail_scale_for(rms, bias, sigma, share):
    """Scale of the heavy-tail Gaussian (times sigma) so that a mixture of N(0, sigma)
    (1 - share) and N(0, scale sigma) (share) plus the bias has the measured RMS."""
    ratio = (rms ** 2 - bias ** 2) / sigma ** 2
    if share <= 0.0 or ratio <= 1.0:
        return 1.0
    return math.sqrt(max((ratio - 1.0 + share) / share, 1.0))


# KITTI camera: no road is visible nearer than about 4.3 m ahead of the bumper (the image's
# bottom row; issue 12, drive 0052).
KITTI_NEAR_LIMIT_M = 4.3


def _normal_tail(x):
    """P(|N(0, 1)| > x)."""
    return math.erfc(x / math.sqrt(2.0))


def fit_heavy_tail(rmse_m, share_over, threshold_m=2.0, tail_scale=3.0, steps=20000):
    """(core sigma, tail share) of a two-Gaussian mixture with both figures of one band.

    Errors are N(0, s) with probability 1 - p and N(0, tail_scale * s) with probability p;
    the RMSE fixes s for each p (rmse^2 = s^2 (1 - p + p tail_scale^2)), and the smallest p
    whose share beyond threshold_m matches is taken. p = 0 (a plain Gaussian of the RMSE)
    when even that has too few errors beyond the threshold.
    """
    def beyond(p):
        s = rmse_m / math.sqrt(1.0 + (tail_scale ** 2 - 1.0) * p)
        return s, (1.0 - p) * _normal_tail(threshold_m / s) \
            + p * _normal_tail(threshold_m / (tail_scale * s))

    for i in range(steps + 1):
        p = 0.5 * i / steps
        s, share = beyond(p)
        if share <= share_over:
            return s, p
    return beyond(0.0)[0], 0.0


@dataclass
class NoiseModel:
    """What a monocular ground-plane ranging node measures of the truth.

    Two longitudinal models:
    - the default law sigma = k * d^2. A ground-plane range d = f*h / (v - cy) has
      dd = d^2 / (f*h) * dv, so a fixed error of the box bottom row gives error growing
      with the square of the distance; k = 0.001 /m is 1% at 10 m and 5% at 50 m (about
      1.2 px of bottom-edge error with the KITTI camera: f = 721 px, h = 1.65 m). Lateral
      noise grows linearly from 0.1 m at 10 m to 0.2 m at 50 m (clamped outside).
    - a measured table (`band_edges_m` set; NoiseModel.measured()): per distance band a
      core sigma and a heavy-tail share (errors tail_scale times larger), fitted to the
      band's RMSE and share of errors beyond 2 m (fit_heavy_tail). Beyond the last band the
      sigma grows with d^2 from the last band's middle (the ground-plane law).
    Errors are drawn independently per frame.
    """

    longitudinal_std_per_m2: float = 0.001
    lateral_std_near_m: float = 0.1
    lateral_std_far_m: float = 0.2
    near_m: float = 10.0
    far_m: float = 50.0
    miss_probability: float = 0.05      # a visible object is not detected in a frame
    max_range_m: float = 80.0           # farther objects are not detected
    half_fov_deg: float = 40.7          # KITTI cam 2: atan(621 px / 721 px)
    # Closer than this the road contact is below the image: the range node reports a
    # distance from size cues (noise as the band's) with STATUS_CUT_OFF_BOTTOM. 0 disables.
    cut_off_m: float = 0.0
    # Measured table (empty: the k * d^2 law above).
    band_edges_m: tuple = ()
    band_sigma_m: tuple = ()            # core longitudinal sigma per band
    band_tail_share: tuple = ()         # share of heavy-tail errors per band
    band_lateral_sigma_m: tuple = ()
    tail_scale: float = 3.0
    # First band, objects beyond cut_off_m (whole): this Gaussian sigma instead; nan: none.
    whole_near_sigma_m: float = math.nan
    # Lateral sigma of objects within near_path_m of the path centre; nan: the band's.
    lateral_near_path_sigma_m: float = math.nan
    near_path_m: float = 5.0
    source: str = ''                    # where the table comes from
    # Measurements carry the model's sigma (longitudinal_std_m, lateral_std_m), as a
    # ranging node with honest uncertainty reports it (measured(): on; default off: NaN).
    report_std: bool = False
    # Held-out ranging figures (from_ranging_errors): mean error per band, its own tail
    # scale per band, lateral core and tail per band; values between band middles are
    # interpolated (a step at a band edge would read as a jump in range).
    band_bias_m: tuple = ()
    band_tail_scale: tuple = ()
    band_lateral_tail_share: tuple = ()
    band_lateral_tail_scale: tuple = ()
    # Share of the core variance drawn once per object (constant over a run), the rest
    # per frame; 0: all white.
    object_bias_share: float = 0.0
    lateral_far_sigma_m: float = math.nan   # objects beyond near_path_m (held-out figures)
    # Per-object parts (held-out figures): relative range error sigma, lateral offset [m].
    object_relative_std: float = 0.0
    object_lateral_offset_std_m: float = 0.0

    @classmethod
    def from_band_errors(cls, errors, tail_scale=3.0, **kwargs):
        fits = [fit_heavy_tail(r, f, errors.threshold_m, tail_scale) for r, f in
                zip(errors.longitudinal_rmse_m, errors.share_over_threshold)]
        return cls(band_edges_m=tuple(errors.edges_m),
                   band_sigma_m=tuple(s for s, _ in fits),
                   band_tail_share=tuple(p for _, p in fits),
                   band_lateral_sigma_m=tuple(errors.lateral_rmse_m), tail_scale=tail_scale,
                   whole_near_sigma_m=errors.whole_near_rmse_m,
                   lateral_near_path_sigma_m=errors.lateral_near_path_rmse_m,
                   source=errors.source, **kwargs)

    @classmethod
    def from_ranging_errors(cls, errors, **kwargs):
        lon = tuple(tail_scale_for(r, b, s, p) for r, b, s, p in zip(
            errors.longitudinal_rms_m, errors.longitudinal_bias_m,
            errors.longitudinal_robust_sigma_m, errors.longitudinal_tail_share))
        lat = tuple(tail_scale_for(r, 0.0, s, p) for r, s, p in zip(
            errors.lateral_rms_m, errors.lateral_robust_sigma_m, errors.lateral_tail_share))
        kwargs.setdefault('lateral_near_path_sigma_m', math.nan)
        share = kwargs.get('object_bias_share', 0.0)
        middles = [0.5 * (a + b) for a, b in zip(errors.edges_m[:-1], errors.edges_m[1:])]
        relative = min(s / d for s, d in zip(errors.longitudinal_robust_sigma_m, middles)
                       if d >= 10.0)
        kwargs.setdefault('object_relative_std', math.sqrt(share) * relative)
        kwargs.setdefault('object_lateral_offset_std_m',
                          math.sqrt(share) * min(errors.lateral_robust_sigma_m))
        return cls(band_edges_m=tuple(errors.edges_m),
                   band_sigma_m=tuple(errors.longitudinal_robust_sigma_m),
                   band_tail_share=tuple(errors.longitudinal_tail_share),
                   band_tail_scale=lon, band_bias_m=tuple(errors.longitudinal_bias_m),
                   band_lateral_sigma_m=tuple(errors.lateral_robust_sigma_m),
                   band_lateral_tail_share=tuple(errors.lateral_tail_share),
                   band_lateral_tail_scale=lat,
                   lateral_far_sigma_m=errors.lateral_far_from_path_m,
                   source=errors.source, **kwargs)

    @classmethod
    def measured(cls, **kwargs):
        """H1's held-out ranging errors, with the KITTI camera's near limit: bias per
        band, a per-object part (OBJECT_BIAS_VARIANCE_SHARE) and white noise with tails."""
        kwargs.setdefault('cut_off_m', KITTI_NEAR_LIMIT_M)
        kwargs.setdefault('report_std', True)
        kwargs.setdefault('object_bias_share', OBJECT_BIAS_VARIANCE_SHARE)
        return cls.from_ranging_errors(MEASURED_RANGING_ERRORS, **kwargs)

    @classmethod
    def label_boxes(cls, **kwargs):
        """Issue 12's label-box errors before its fixes (white, the first suite's)."""
        kwargs.setdefault('cut_off_m', KITTI_NEAR_LIMIT_M)
        kwargs.setdefault('report_std', True)
        return cls.from_band_errors(MEASURED_LABEL_BOX_ERRORS, **kwargs)

    @property
    def banded(self):
        return len(self.band_edges_m) > 1

    def _band(self, distance_m):
        edges = self.band_edges_m
        return min(max(int(np.searchsorted(edges, distance_m, side='right')) - 1, 0),
                   len(edges) - 2)

    def _far_factor(self, distance_m):
        """d^2 growth beyond the last band, from its middle; 1 inside the table."""
        last = 0.5 * (self.band_edges_m[-2] + self.band_edges_m[-1])
        return max(distance_m / last, 1.0) ** 2 if distance_m > self.band_edges_m[-1] else 1.0

    @property
    def smooth(self):
        """Held-out figures: interpolated between band middles, bias per band."""
        return len(self.band_bias_m) > 0

    def _between(self, values, distance_m):
        """A band figure at this distance, linear between the band middles."""
        edges = np.asarray(self.band_edges_m, float)
        return float(np.interp(distance_m, 0.5 * (edges[:-1] + edges[1:]), values))

    def longitudinal_core_std_m(self, distance_m):
        """Sigma of the Gaussian core (the whole noise for the k * d^2 law) [m]."""
        if not self.banded:
            return self.longitudinal_std_per_m2 * np.square(distance_m)
        if self.smooth:
            return self._between(self.band_sigma_m, distance_m) * self._far_factor(distance_m)
        return self.band_sigma_m[self._band(distance_m)] * self._far_factor(distance_m)

    def longitudinal_object_std_m(self, distance_m):
        """Sigma of the per-object part of the range error at this distance [m]."""
        return min(self.object_relative_std * distance_m,
                   float(self.longitudinal_core_std_m(distance_m)))

    def longitudinal_white_std_m(self, distance_m):
        """Sigma of the per-frame part of the core [m] (what hides a change of motion)."""
        core = float(self.longitudinal_core_std_m(distance_m))
        return math.sqrt(max(core ** 2 - self.longitudinal_object_std_m(distance_m) ** 2,
                             0.0))

    def bias_m(self, distance_m):
        """Mean error (measured minus true) at this distance [m]."""
        return self._between(self.band_bias_m, distance_m) if self.smooth else 0.0

    def tail_share(self, distance_m):
        return self.band_tail_share[self._band(distance_m)] if self.banded else 0.0

    def tail_scale_at(self, distance_m):
        if self.band_tail_scale:
            return self.band_tail_scale[self._band(distance_m)]
        return self.tail_scale

    def longitudinal_std_m(self, distance_m):
        """RMS longitudinal error at this distance (core and tail together) [m]."""
        if not self.banded:
            return self.longitudinal_std_per_m2 * np.square(distance_m)
        p = self.tail_share(distance_m)
        return float(math.sqrt(self.longitudinal_core_std_m(distance_m) ** 2 * (
            1.0 - p + p * self.tail_scale_at(distance_m) ** 2) + self.bias_m(distance_m) ** 2))

    def lateral_std_m(self, distance_m):
        if self.smooth:
            return self._between(self.band_lateral_sigma_m, distance_m)
        if self.banded:
            return self.band_lateral_sigma_m[self._band(distance_m)]
        return np.interp(distance_m, [self.near_m, self.far_m],
                         [self.lateral_std_near_m, self.lateral_std_far_m])

    def object_lateral_std_m(self, distance_m, lateral_m):
        """Lateral sigma of one object (near-path objects apart) [m]."""
        if self.banded and math.isfinite(self.lateral_near_path_sigma_m) \
                and abs(lateral_m) < self.near_path_m:
            return self.lateral_near_path_sigma_m
        if math.isfinite(self.lateral_far_sigma_m) and abs(lateral_m) >= self.near_path_m:
            return self.lateral_far_sigma_m
        return float(self.lateral_std_m(distance_m))

    def draw_lateral_error_m(self, distance_m, lateral_m, rng, object_z=0.0):
        """Lateral error: per-object part (object_z, N(0, 1) per object) and white part,
        the white part with the band's tail (held-out figures near the path)."""
        sigma = self.object_lateral_std_m(distance_m, lateral_m)
        if not self.smooth:
            return float(rng.normal(0.0, sigma))
        own = min(self.object_lateral_offset_std_m, sigma)
        band = self._band(distance_m)
        white = math.sqrt(sigma ** 2 - own ** 2)
        near = abs(lateral_m) < self.near_path_m
        if near and rng.random() < self.band_lateral_tail_share[band]:
            white = sigma * self.band_lateral_tail_scale[band]
        return float(object_z * own + rng.normal(0.0, white))

    def band_figures(self, distance_m, threshold_m=2.0):
        """(RMSE, share beyond threshold_m) the model gives at this distance."""
        core, p = float(self.longitudinal_core_std_m(distance_m)), self.tail_share(distance_m)
        share = (1.0 - p) * _normal_tail(threshold_m / core) \
            + p * _normal_tail(threshold_m / (self.tail_scale * core))
        return float(self.longitudinal_std_m(distance_m)), share

    def whole_near(self, distance_m):
        """A whole object in the first band (beyond the near limit) with its own sigma."""
        return self.banded and math.isfinite(self.whole_near_sigma_m) \
            and self._band(distance_m) == 0 and distance_m >= self.cut_off_m

    def object_std_m(self, distance_m):
        """RMS longitudinal error of one object at this distance (whole near ones apart)."""
        if self.whole_near(distance_m):
            return self.whole_near_sigma_m
        return float(self.longitudinal_std_m(distance_m))

    def reported_std_m(self, distance_m):
        """The longitudinal sigma a measurement carries: held-out figures, the robust
        (core) sigma, as ranging's per-object sigma (66-75 % within 1 sigma); else the
        RMS. Lateral: the robust sigma too (as drawn)."""
        if self.smooth:
            return float(self.longitudinal_core_std_m(distance_m))
        return self.object_std_m(distance_m)

    def draw_longitudinal_error_m(self, distance_m, rng, object_z=0.0):
        """Bias + per-object part (object_z: N(0, 1), drawn once per object) + white
        part (with the heavy tail)."""
        if self.whole_near(distance_m):
            return float(rng.normal(0.0, self.whole_near_sigma_m))
        core = float(self.longitudinal_core_std_m(distance_m))
        sigma = self.longitudinal_white_std_m(distance_m)
        if self.banded and rng.random() < self.tail_share(distance_m):
            sigma = core * self.tail_scale_at(distance_m)
        # The per-object part is a relative error: range and range rate scale alike.
        own = self.longitudinal_object_std_m(distance_m)
        return float(self.bias_m(distance_m) + object_z * own + rng.normal(0.0, sigma))

    def in_view(self, truth):
        if truth.longitudinal_m <= 0.0:
            return False
        if math.hypot(truth.longitudinal_m, truth.lateral_m) > self.max_range_m:
            return False
        return math.degrees(math.atan2(abs(truth.lateral_m), truth.longitudinal_m)) \
            <= self.half_fov_deg


def measure_frame(frame, noise, rng, object_errors=None):
    """Noisy measurements of one frame's visible, detected objects.

    `object_errors`: {track_id: (z_longitudinal, z_lateral)}, the per-object error draws
    (N(0, 1)) kept over a run (`measure` keeps them); filled here for new objects. None:
    per-frame errors only (object_bias_share must be 0 then to mean anything).
    """
    measurements = []
    for truth in frame.objects:
        if not truth.visible or not noise.in_view(truth) or rng.random() < noise.miss_probability:
            continue
        z = (0.0, 0.0)
        if object_errors is not None and noise.object_bias_share > 0.0:
            if truth.track_id not in object_errors:
                object_errors[truth.track_id] = tuple(rng.normal(0.0, 1.0, 2))
            z = object_errors[truth.track_id]
        distance = math.hypot(truth.longitudinal_m, truth.lateral_m)
        longitudinal = truth.longitudinal_m + noise.draw_longitudinal_error_m(distance, rng,
                                                                              z[0])
        lateral_std = noise.object_lateral_std_m(distance, truth.lateral_m)
        lateral = truth.lateral_m + noise.draw_lateral_error_m(distance, truth.lateral_m, rng,
                                                               z[1])
        status = STATUS_OK
        if truth.longitudinal_m < noise.cut_off_m:
            status = STATUS_CUT_OFF_BOTTOM      # size cues; the contact row is not seen
            if not noise.banded:                # the k * d^2 law: its old upper bound
                longitudinal = noise.cut_off_m
        std = (noise.reported_std_m(distance), lateral_std) \
            if noise.report_std else (math.nan, math.nan)
        measurements.append(Measurement(
            class_name=truth.class_name, longitudinal_m=float(max(longitudinal, 0.0)),
            lateral_m=float(lateral), status=status, longitudinal_std_m=std[0],
            lateral_std_m=std[1], width_m=2.0 * HALF_WIDTH_M.get(truth.class_name, 0.9),
            truth_id=truth.track_id))
    return measurements


def measure(scenario, noise, rng):
    """Per frame, the measurements of the visible objects (noisy, with random misses);
    per-object errors are drawn once per actor and kept over the run."""
    object_errors = {}
    return [measure_frame(frame, noise, rng, object_errors) for frame in scenario.frames]


# The tracker scenarios (issue 5). Speeds in m/s; 50 km/h = 13.89 m/s.

def lead_car_braking():
    """Both at 15 m/s, 30 m apart; the lead brakes at 4 m/s^2, the ego 1 s later."""
    lead = Actor(1, 'Car', x=Axis(30.0, 15.0, accelerations=((1.5, -4.0),)), y=0.0)
    ego = Axis(0.0, 15.0, accelerations=((2.5, -4.0),))
    return simulate('lead_car_braking', [lead], ego, duration_s=7.0,
                    events={'brake_start_s': 1.5},
                    description='lead car brakes to a stop, ego follows 1 s later')


def car_cutting_in():
    """Ego at 25 m/s; a slower car in the left lane cuts in 30 m ahead, a truck on the right."""
    cutter = Actor(1, 'Car', x=Axis(30.0, 22.0),
                   y=Axis(3.5, 0.0, accelerations=((1.0, -1.0), (2.0, 0.0), (4.5, 1.0),
                                                   (5.5, 0.0)), stop_at_zero=False))
    truck = Actor(2, 'Truck', x=Axis(45.0, 24.0), y=-3.5)
    return simulate('car_cutting_in', [cutter, truck], Axis(0.0, 25.0), duration_s=7.0,
                    events={'cut_in_start_s': 1.0, 'cut_in_end_s': 5.5},
                    description='car in the left lane moves into the ego lane in 4.5 s')


def pedestrians_crossing():
    """Ego at 3 m/s; two walkers 1 m apart in depth cross each other in the ego lane."""
    speed = 1.4     # typical walking speed
    start = 4.5     # lateral start on either side [m]
    left = Actor(1, 'Pedestrian', x=Axis(25.0), y=Axis(start, -speed, stop_at_zero=False))
    right = Actor(2, 'Pedestrian', x=Axis(26.0), y=Axis(-start, speed, stop_at_zero=False))
    return simulate('pedestrians_crossing', [left, right], Axis(0.0, 3.0), duration_s=6.5,
                    events={'crossing_s': start / speed},
                    description='two pedestrians cross each other in front of the car')


def occluded_car():
    """A car changing lanes ahead is hidden for 5 frames (0.5 s), e.g. behind a truck."""
    car = Actor(1, 'Car', x=Axis(28.0, 12.0),
                y=Axis(-3.5, 0.0, accelerations=((1.0, 0.875), (3.0, -0.875), (5.0, 0.0)),
                       stop_at_zero=False),
                hidden=((2.5, 3.0),))
    return simulate('occluded_car', [car], Axis(0.0, 14.0), duration_s=6.0,
                    events={'occlusion_start_s': 2.5, 'occlusion_end_s': 3.0},
                    description='car closing in and changing lanes, occluded for 5 frames')


TRACKER_SCENARIOS = {
    'lead_car_braking': lead_car_braking,
    'car_cutting_in': car_cutting_in,
    'pedestrians_crossing': pedestrians_crossing,
    'occluded_car': occluded_car,
}
