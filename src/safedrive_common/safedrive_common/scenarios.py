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

# Half widths used to decide whether the ego car touches an actor [m]. Ego: a KITTI-sized
# passenger car, 1.8 m wide. Actors: typical widths of the class.
EGO_HALF_WIDTH_M = 0.9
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


@dataclass
class NoiseModel:
    """What a monocular ground-plane ranging node measures of the truth.

    Longitudinal noise: sigma = k * d^2. A ground-plane range d = f*h / (v - cy) has
    dd = d^2 / (f*h) * dv, so a fixed error of the box bottom row gives error growing with
    the square of the distance; k = 0.001 /m is 1% at 10 m and 5% at 50 m (about 1.2 px
    of bottom-edge error with the KITTI camera: f = 721 px, h = 1.65 m).
    Lateral noise grows linearly from 0.1 m at 10 m to 0.2 m at 50 m (clamped outside).
    """

    longitudinal_std_per_m2: float = 0.001
    lateral_std_near_m: float = 0.1
    lateral_std_far_m: float = 0.2
    near_m: float = 10.0
    far_m: float = 50.0
    miss_probability: float = 0.05      # a visible object is not detected in a frame
    max_range_m: float = 80.0           # farther objects are not detected
    half_fov_deg: float = 40.7          # KITTI cam 2: atan(621 px / 721 px)
    # Closer than this the box is cut by the image bottom: the range node reports this
    # distance (an upper bound) with STATUS_CUT_OFF_BOTTOM. 0 disables. KITTI: the road is
    # visible from about 5.9 m in front of the camera (1.65 m / tan(15.6 deg)).
    cut_off_m: float = 0.0

    def longitudinal_std_m(self, distance_m):
        return self.longitudinal_std_per_m2 * np.square(distance_m)

    def lateral_std_m(self, distance_m):
        return np.interp(distance_m, [self.near_m, self.far_m],
                         [self.lateral_std_near_m, self.lateral_std_far_m])

    def in_view(self, truth):
        if truth.longitudinal_m <= 0.0:
            return False
        if math.hypot(truth.longitudinal_m, truth.lateral_m) > self.max_range_m:
            return False
        return math.degrees(math.atan2(abs(truth.lateral_m), truth.longitudinal_m)) \
            <= self.half_fov_deg


def measure_frame(frame, noise, rng):
    """Noisy measurements of one frame's visible, detected objects."""
    measurements = []
    for truth in frame.objects:
        if not truth.visible or not noise.in_view(truth) or rng.random() < noise.miss_probability:
            continue
        distance = math.hypot(truth.longitudinal_m, truth.lateral_m)
        longitudinal = truth.longitudinal_m + rng.normal(0.0, noise.longitudinal_std_m(distance))
        lateral = truth.lateral_m + rng.normal(0.0, noise.lateral_std_m(distance))
        status = STATUS_OK
        if truth.longitudinal_m < noise.cut_off_m:
            longitudinal, status = noise.cut_off_m, STATUS_CUT_OFF_BOTTOM
        measurements.append(Measurement(
            class_name=truth.class_name, longitudinal_m=float(max(longitudinal, 0.0)),
            lateral_m=float(lateral), status=status, truth_id=truth.track_id))
    return measurements


def measure(scenario, noise, rng):
    """Per frame, the measurements of the visible objects (noisy, with random misses)."""
    return [measure_frame(frame, noise, rng) for frame in scenario.frames]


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
