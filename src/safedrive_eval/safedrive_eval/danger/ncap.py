# SPDX-License-Identifier: Apache-2.0
"""Scenarios of the danger suite, built with safedrive_common.scenarios.

Euro NCAP CCRs / CCRm / CCRb and crossings, NHTSA's three FCW confirmation tests, braking
leads, and cases where nothing may happen (queues, passes of cyclists and pedestrians,
following at 2 s, oncoming traffic, parked cars). Each builder returns a scenario spec
(actors, ego motion, duration, events) so the suite can also re-run the truth with the ego
braking when EBA is requested. The ego car keeps its motion otherwise (the driver does not
react): that is how the warning timing is judged. Speeds in km/h in the names, m/s
inside. Right-hand traffic: the kerb is on the right (negative lateral), the adjacent
lane on the left.
"""
from dataclasses import dataclass, field

from safedrive_common.scenarios import Actor, Axis, EGO_HALF_WIDTH_M, HALF_WIDTH_M, simulate

KMH = 1.0 / 3.6
TARGET_ID = 1            # track_id of the actor the warning is about in every scenario
START_TTC_S = 7.0        # collision targets start this far in time ahead of the ego car
MAX_START_M = 90.0       # ...but no farther (detection ends at 80 m anyway)


@dataclass
class ScenarioSpec:
    name: str
    group: str               # CCRs, CCRm, CCRb, pedestrian, cyclist, non-collision
    actors: list
    ego_speed_mps: float
    duration_s: float
    events: dict = field(default_factory=dict)
    description: str = ''
    ego_accelerations: tuple = ()     # (start_s, m/s^2) of the ego's own motion

    def ego_axis(self, brake_at_s=None, deceleration_mps2=0.0):
        """Ego motion, or braking from `brake_at_s` on (EBA re-run)."""
        accelerations = tuple(self.ego_accelerations)
        if brake_at_s is not None:
            accelerations = tuple((t, a) for t, a in accelerations if t < brake_at_s) \
                + ((brake_at_s, -deceleration_mps2),)
        return Axis(0.0, self.ego_speed_mps, accelerations=accelerations)

    def simulate(self, ego_brake_at_s=None, ego_deceleration_mps2=0.0):
        """The truth, sampled at 10 Hz (ending at an impact)."""
        return simulate(self.name, self.actors,
                        self.ego_axis(ego_brake_at_s, ego_deceleration_mps2),
                        self.duration_s, events=self.events, description=self.description)


def _start_gap_m(closing_mps):
    return min(max(closing_mps * START_TTC_S, 25.0), MAX_START_M)


def ccrs(ego_kmh):
    """Car-to-car rear stationary: the target stands in the ego lane."""
    v = ego_kmh * KMH
    gap = _start_gap_m(v)
    target = Actor(TARGET_ID, 'Car', x=Axis(gap), y=0.0)
    return ScenarioSpec(f'CCRs {ego_kmh} km/h', 'CCRs', [target], v, gap / v + 1.0,
                        description='stationary car in the ego lane')


def ccrm(ego_kmh, target_kmh=20):
    """Car-to-car rear moving: a slower target (20 km/h) in the ego lane."""
    v, vt = ego_kmh * KMH, target_kmh * KMH
    gap = _start_gap_m(v - vt)
    target = Actor(TARGET_ID, 'Car', x=Axis(gap, vt), y=0.0)
    return ScenarioSpec(f'CCRm {ego_kmh} km/h', 'CCRm', [target], v,
                        gap / (v - vt) + 1.0, description=f'target at {target_kmh} km/h')


def ccrb(deceleration_mps2, headway_m, speed_kmh=50, brake_at_s=2.0):
    """Car-to-car rear braking: both at 50 km/h, the target brakes at `brake_at_s`."""
    v = speed_kmh * KMH
    target = Actor(TARGET_ID, 'Car', x=Axis(headway_m, v, accelerations=(
        (brake_at_s, -deceleration_mps2),)), y=0.0)
    return ScenarioSpec(f'CCRb -{deceleration_mps2:g} m/s2 {headway_m:g} m', 'CCRb',
                        [target], v, 20.0, events={'brake_start_s': brake_at_s},
                        description=f'both {speed_kmh} km/h, {headway_m} m apart, target '
                        f'brakes at {deceleration_mps2} m/s^2')


def _crossing(group, class_name, ego_kmh, crossing_kmh, start_lateral_m, walk_at_s):
    """A road user crossing from the right, hit at the ego car's centre line.

    It stands (visible) at `start_lateral_m` until `walk_at_s`, then crosses at
    `crossing_kmh`; the ego car is placed so that it arrives when the user is at lateral 0.
    """
    v, vc = ego_kmh * KMH, crossing_kmh * KMH
    arrive_s = walk_at_s + abs(start_lateral_m) / vc
    x = v * arrive_s
    # Reach full speed within 0.1 s (a step, as the Euro NCAP dummies almost do).
    lateral = Axis(start_lateral_m, 0.0, accelerations=((walk_at_s, vc / 0.1),
                                                        (walk_at_s + 0.1, 0.0)),
                   stop_at_zero=False)
    user = Actor(TARGET_ID, class_name, x=Axis(x), y=lateral)
    return ScenarioSpec(
        f'{group} {crossing_kmh} km/h, ego {ego_kmh} km/h', group, [user], v,
        arrive_s + 1.0, events={'walk_start_s': walk_at_s, 'crossing_point_s': arrive_s},
        description=f'{class_name} crossing from {abs(start_lateral_m)} m right')


def pedestrian_crossing(ego_kmh):
    """Walks at 5 km/h from the kerb side, 4 m right of the ego path centre."""
    return _crossing('pedestrian', 'Pedestrian', ego_kmh, 5, -4.0, walk_at_s=1.0)


def cyclist_crossing(ego_kmh):
    """Rides at 15 km/h across the road, from 15 m right (a cycle path crossing)."""
    return _crossing('cyclist', 'Cyclist', ego_kmh, 15, -15.0, walk_at_s=0.0)


def braking_lead(speed_kmh, headway_m, deceleration_mps2, brake_at_s=2.0, group='braking lead',
                 name=None):
    """Lead car at the ego's speed `headway_m` ahead brakes at `brake_at_s` until it stops."""
    v = speed_kmh * KMH
    lead = Actor(TARGET_ID, 'Car', x=Axis(headway_m, v, accelerations=(
        (brake_at_s, -deceleration_mps2),)), y=0.0)
    return ScenarioSpec(name or f'lead brakes -{deceleration_mps2:g} m/s2, {headway_m:g} m, '
                        f'{speed_kmh} km/h', group, [lead], v, 20.0,
                        events={'brake_start_s': brake_at_s},
                        description=f'both {speed_kmh} km/h, {headway_m} m apart, lead brakes '
                        f'at {deceleration_mps2} m/s^2 to a stop')


# NHTSA FCW confirmation test (2013): first warning at TTC >= these [s]. Decelerating lead:
# TTC with the lead's deceleration (time to impact), ego at constant speed.
NHTSA_STOPPED_TTC_S = 2.1
NHTSA_SLOWER_TTC_S = 2.0
NHTSA_DECELERATING_TTC_S = 2.4


def nhtsa_stopped_lead():
    spec = ccrs(72)
    spec.name, spec.group = 'NHTSA stopped lead, ego 72 km/h', 'NHTSA'
    spec.events['nhtsa_ttc_s'] = NHTSA_STOPPED_TTC_S
    return spec


def nhtsa_slower_lead():
    spec = ccrm(72, target_kmh=32)
    spec.name, spec.group = 'NHTSA slower lead, 72 vs 32 km/h', 'NHTSA'
    spec.events['nhtsa_ttc_s'] = NHTSA_SLOWER_TTC_S
    return spec


def nhtsa_decelerating_lead():
    spec = braking_lead(72, 30.0, 0.3 * 9.81, group='NHTSA',
                        name='NHTSA decelerating lead, both 72 km/h, 30 m, -0.3 g')
    spec.events['nhtsa_impact_s'] = NHTSA_DECELERATING_TTC_S
    return spec


def standing_queue(gap_m):
    """Ego stopped (speed 0) behind a stopped car; nearer than 4.3 m its road contact is
    below the image (the measured noise model's cut-off)."""
    lead = Actor(TARGET_ID, 'Car', x=Axis(gap_m), y=0.0)
    return ScenarioSpec(f'standing queue, car {gap_m:g} m ahead', 'queue', [lead], 0.0, 10.0,
                        description='ego and the car ahead stand still')


def creeping_queue(gap_m, creep_kmh=5):
    """Stop and go: the lead creeps off, stops again; the ego does the same 0.5 s later."""
    a = creep_kmh * KMH / 2.0          # reach the creep speed in 2 s
    lead_phases = ((1.0, a), (3.0, 0.0), (6.0, -a), (8.0, 0.0))
    ego_phases = tuple((t + 0.5, acc) for t, acc in lead_phases)
    lead = Actor(TARGET_ID, 'Car', x=Axis(gap_m, 0.0, accelerations=lead_phases), y=0.0)
    return ScenarioSpec(f'creeping queue, {gap_m:g} m, {creep_kmh} km/h', 'queue', [lead], 0.0,
                        10.0, ego_accelerations=ego_phases,
                        description=f'lead and ego creep to {creep_kmh} km/h and stop, ego '
                        '0.5 s behind')


def pass_road_user(class_name, ego_kmh, user_kmh, clearance_m):
    """Overtake a cyclist / pedestrian going the same way on the kerb side.

    `clearance_m`: gap between the ego's right side and the user's left side.
    """
    v, vu = ego_kmh * KMH, user_kmh * KMH
    lateral = -(EGO_HALF_WIDTH_M + HALF_WIDTH_M[class_name] + clearance_m)
    user = Actor(TARGET_ID, class_name, x=Axis(40.0, vu), y=lateral)
    return ScenarioSpec(f'pass {class_name.lower()} {user_kmh} km/h at {clearance_m:g} m, ego '
                        f'{ego_kmh} km/h', 'pass', [user], v, 40.0 / (v - vu) + 0.5,
                        events={'clearance_m': clearance_m},
                        description=f'{class_name} riding / walking along the kerb')


def adjacent_lane_pass(ego_kmh=50, other_kmh=30):
    v, vo = ego_kmh * KMH, other_kmh * KMH
    other = Actor(TARGET_ID, 'Car', x=Axis(40.0, vo), y=3.5)
    return ScenarioSpec(f'pass car in adjacent lane (3.5 m) {ego_kmh} km/h', 'non-collision',
                        [other], v, 40.0 / (v - vo) + 1.0,
                        description=f'ego overtakes a car at {other_kmh} km/h, 3.5 m left')


def oncoming_adjacent_lane(ego_kmh=50):
    v = ego_kmh * KMH
    other = Actor(TARGET_ID, 'Car', x=Axis(80.0, -v), y=3.5)
    return ScenarioSpec(f'oncoming car in adjacent lane (3.5 m) {ego_kmh} km/h',
                        'non-collision', [other], v, 80.0 / (2 * v) + 0.5,
                        description='car at the same speed in the opposite direction')


def parked_car(ego_kmh=50, lateral_m=-2.5):
    v = ego_kmh * KMH
    parked = Actor(TARGET_ID, 'Car', x=Axis(70.0), y=lateral_m)
    return ScenarioSpec(f'parked car on kerb side ({-lateral_m:g} m) {ego_kmh} km/h',
                        'non-collision', [parked], v, 70.0 / v + 0.5,
                        description=f'stationary car {-lateral_m} m right of the path centre')


def parked_row(ego_kmh=30, lateral_m=-2.5):
    """Three cars parked nose to tail on the kerb side (a track may hop between them)."""
    v = ego_kmh * KMH
    cars = [Actor(TARGET_ID + i, 'Car', x=Axis(40.0 + 5.5 * i), y=lateral_m) for i in range(3)]
    return ScenarioSpec(f'parked row ({-lateral_m:g} m) {ego_kmh} km/h', 'non-collision', cars,
                        v, 51.0 / v + 0.5, description='three parked cars, 5.5 m apart')


def lead_car_gap(ego_kmh, gap_s=2.0):
    v = ego_kmh * KMH
    lead = Actor(TARGET_ID, 'Car', x=Axis(v * gap_s, v), y=0.0)
    return ScenarioSpec(f'lead car {gap_s:g} s gap {ego_kmh} km/h', 'lead car', [lead], v,
                        10.0, description=f'lead car at the same speed, {gap_s} s ahead')


# Groups in which nothing may happen: no EBA, nothing above level 1 (issue 14).
NON_COLLISION_GROUPS = ('queue', 'pass', 'non-collision', 'lead car')


def all_scenarios():
    specs = [ccrs(kmh) for kmh in (10, 20, 30, 40, 50)]
    specs += [ccrm(kmh) for kmh in (30, 40, 50, 60, 70, 80)]
    specs += [ccrb(decel, headway) for decel in (2.0, 6.0) for headway in (12.0, 40.0)]
    specs += [nhtsa_stopped_lead(), nhtsa_slower_lead(), nhtsa_decelerating_lead()]
    specs += [braking_lead(50, gap, decel) for gap in (20.0, 30.0, 40.0)
              for decel in (4.0, 6.0, 8.0)]
    specs += [pedestrian_crossing(kmh) for kmh in (30, 50)]
    specs += [cyclist_crossing(kmh) for kmh in (30, 50)]
    specs += [standing_queue(gap) for gap in (2.5, 4.0, 6.0)]
    specs += [creeping_queue(gap) for gap in (3.0, 5.0)]
    specs += [pass_road_user('Cyclist', ego, user, clearance)
              for ego, user in ((30, 15), (50, 25)) for clearance in (0.5, 1.0, 1.5)]
    specs += [pass_road_user('Pedestrian', ego, 5, clearance) for ego in (30, 50)
              for clearance in (0.5, 1.5)]
    specs += [adjacent_lane_pass(), oncoming_adjacent_lane(50), oncoming_adjacent_lane(80),
              parked_car(50), parked_car(30, -2.2), parked_row()]
    specs += [lead_car_gap(kmh) for kmh in (30, 50, 80, 100, 130)]
    return specs
