# SPDX-License-Identifier: Apache-2.0
"""The default profile: forward-collision-warning decisions that respect uncertainty.

Per object the kinematics and their 1-sigma come from the track (covariance, or the std
fields): gap x (near face), closing speed c = -vx, closing acceleration a (history.py,
positive: the gap closes faster and faster), lateral position y and velocity vy.

A closing speed or acceleration counts only when it is significant against its own
sigma (one-sided, `significance_sigma`); a lateral velocity only beyond
`crossing_significance_sigma`. Each level (1, 2, 3, EBA) has its own confidence k
(`level_confidence_sigma`, EBA the strictest) and is given only when the danger holds at
k sigma, i.e. with the conservative values x + k sigma_x, c - k sigma_c and
max(a - k sigma_a, 0) (a one-sided test of each), and with the object in the ego's path
at the predicted arrival: |y(t)| + k sigma_y(t) below the half widths of ego and object
together (`ego_width_m`, the track's width or the class prior). Closing speed, closing
acceleration and lateral velocity come from the tracker or, when its sigma is smaller, from
a fit to the track's own range measurements (history.RangeFit). The score at a level is the
highest of
- a time score: time to impact (with the lead's deceleration, and the lead stopping when
  the ego speed is known) divided by the class vulnerability, through `ttc_levels_s`
  onto D = 7, 8, 9, 10, when avoiding the impact needs at least
  `time_min_deceleration_mps2` of braking after the reaction time;
- a warning score: the deceleration the ego needs when the driver brakes after
  `reaction_time_s`, through `warning_deceleration_levels_mps2` onto D = 7, 8, 9;
- an EBA score: 10 when braking after `brake_latency_s` needs `eba_deceleration_mps2`;
capped at the top of that level, and D is the highest over the levels. Besides: a headway
score (7, level 1, following closer than `headway_warning_s`), a close-pass score (7,
level 1: a pedestrian or cyclist passed closer than `close_pass_clearance_m`) and the
paper's distance score capped below level 1. With the ego standing still nothing is above
level 1 (there is nothing left to brake). Without an ego speed (None) the criteria that
need it are skipped (`skipped_criteria`) and the rest use relative motion only.
"""
from dataclasses import dataclass
import math

import numpy as np

from safedrive_danger.common import (cap, distance_score, ObjectDanger, zone_coefficient,
                                     zone_of)
from safedrive_danger.levels import (CRITERION_DISTANCE, CRITERION_INTERSECTION,
                                     CRITERION_NONE, CRITERION_TIME_TO_COLLISION,
                                     haptic_level, ZONE_DANGER, ZONE_IGNORED)

# Highest D of each level (Table 3: [7, 8) is level 1, ...): a level's score stays in it.
LEVEL_TOPS = (8.0 - 1e-6, 9.0 - 1e-6, 10.0 - 1e-6, 10.0)
LEVEL_1_DANGER = 7.0
VULNERABLE_CLASSES = ('Pedestrian', 'Cyclist')

# Names of the criteria a missing ego speed skips (Danger.skipped_criteria).
SKIPPED_WITHOUT_EGO_SPEED = (
    'headway: no ego speed (time gap = distance / ego speed)',
    'standstill: no ego speed (a standing ego caps the level at 1)',
    'lead_stop: no ego speed (a braking lead is assumed to go on braking)')


@dataclass
class Kinematics:
    """One object's relative motion with 1-sigma uncertainties (closing positive)."""

    gap_m: float
    gap_std_m: float
    closing_mps: float
    closing_std_mps: float
    accel_mps2: float
    accel_std_mps2: float
    lateral_m: float
    lateral_std_m: float
    lateral_speed_mps: float       # used for the prediction (0 unless significant)
    lateral_speed_std_mps: float
    lateral_covariance: float      # cov(y, vy)
    corridor_half_width_m: float   # ego half width + object half width

    def lateral_at(self, t_s):
        """(predicted lateral position, its 1-sigma) after t_s."""
        variance = self.lateral_std_m ** 2 + 2.0 * t_s * self.lateral_covariance \
            + (t_s * self.lateral_speed_std_mps) ** 2
        return self.lateral_m + self.lateral_speed_mps * t_s, math.sqrt(max(variance, 0.0))

    def clearance_at(self, t_s):
        """Nominal gap between the sides of ego and object after t_s [m]; < 0 overlap."""
        return abs(self.lateral_at(t_s)[0]) - self.corridor_half_width_m

    def in_path(self, t_s, k):
        """Is the object in the ego's path after t_s with k-sigma confidence?"""
        lateral, sigma = self.lateral_at(t_s)
        return abs(lateral) + k * sigma < self.corridor_half_width_m


def time_to_impact_s(gap_m, closing_mps, accel_mps2=0.0, ego_speed_mps=None):
    """Time until the gap closes [s]; +inf if it never does.

    A positive closing acceleration (a braking lead) shortens it; a negative one is
    ignored, so an acceleration estimate never delays a warning. With the ego speed known
    a braking lead stops (its speed ego - closing reaches 0) and closes no faster after.
    """
    if gap_m <= 0.0:
        return 0.0
    a = max(accel_mps2, 0.0)
    constant = gap_m / closing_mps if closing_mps > 0.0 else math.inf
    if a <= 0.0:
        return constant
    t = (-closing_mps + math.sqrt(closing_mps ** 2 + 2.0 * a * gap_m)) / a
    if ego_speed_mps is None:
        return t
    lead_speed = ego_speed_mps - closing_mps
    if lead_speed <= 0.0:
        return constant          # the lead stands already: no more closing acceleration
    stop_s = lead_speed / a
    if t <= stop_s:
        return t
    gap_at_stop = gap_m - closing_mps * stop_s - 0.5 * a * stop_s ** 2
    return stop_s + gap_at_stop / ego_speed_mps if ego_speed_mps > 0.0 else math.inf


def required_deceleration_mps2(gap_m, closing_mps, accel_mps2, delay_s, ego_speed_mps=None):
    """Ego deceleration that avoids the impact if braking starts after `delay_s`.

    During the delay the gap keeps closing; after it the ego must cancel the closing speed
    within the remaining gap and match the lead's deceleration (a + c^2 / (2 gap)), unless
    the lead stops first (ego speed known): then the ego must stop behind where the lead
    stops (v^2 / (2 (gap + u^2 / (2 a)))). +inf when the gap is gone before.
    """
    a = max(accel_mps2, 0.0)
    lead_speed = math.inf if ego_speed_mps is None else ego_speed_mps - closing_mps
    if lead_speed <= 0.0:
        a = 0.0                       # the lead stands: its deceleration is over
    braking_s = min(delay_s, lead_speed / a) if a > 0.0 else 0.0
    closing = closing_mps + a * braking_s
    gap = gap_m - closing_mps * braking_s - 0.5 * a * braking_s ** 2 \
        - closing * (delay_s - braking_s)
    if closing <= 0.0 and a <= 0.0:
        return 0.0
    if gap <= 0.0:
        return math.inf
    matching = a + max(closing, 0.0) ** 2 / (2.0 * gap)
    if a <= 0.0 or ego_speed_mps is None:
        return matching
    lead_after = ego_speed_mps - closing
    if lead_after <= 0.0:
        return closing ** 2 / (2.0 * gap)      # the lead stood still by the end of the delay
    match_s = 2.0 * gap / closing if closing > 0.0 else math.inf
    if match_s <= lead_after / a:
        return matching                         # speeds match before the lead stops
    return ego_speed_mps ** 2 / (2.0 * (gap + lead_after ** 2 / (2.0 * a)))


def time_score(ttc_s, config):
    """D from a TTC: ttc_no_danger_s -> 0, ttc_levels_s -> 7, 8, 9, 10, linear between."""
    l1, l2, l3, eba = config.ttc_levels_s
    return float(np.interp(ttc_s, [eba, l3, l2, l1, config.ttc_no_danger_s],
                           [10.0, 9.0, 8.0, 7.0, 0.0])) if math.isfinite(ttc_s) else 0.0


def deceleration_score(gap_m, closing_mps, accel_mps2, ego_speed_mps, config, driver=None):
    """max(warning score from the driver's required deceleration, EBA score).

    `driver`: the driver's required deceleration when the caller has it already."""
    if driver is None:
        driver = required_deceleration_mps2(gap_m, closing_mps, accel_mps2,
                                            config.reaction_time_s, ego_speed_mps)
    l1, l2, l3 = config.warning_deceleration_levels_mps2
    warning = float(np.interp(min(driver, 1e6), [config.deceleration_no_danger_mps2, l1, l2,
                                                 l3], [0.0, 7.0, 8.0, 9.0]))
    system = required_deceleration_mps2(gap_m, closing_mps, accel_mps2,
                                        config.brake_latency_s, ego_speed_mps)
    return 10.0 if system >= config.eba_deceleration_mps2 else warning


def proximity_score(obj, zone, config):
    distance = math.hypot(obj.longitudinal_m, obj.lateral_m)
    danger = distance_score(distance, zone, config) * zone_coefficient(zone, config) \
        * config.vulnerability_of(obj.class_name)
    return min(danger, config.proximity_max_danger)


def velocity_known(obj, config):
    return obj.velocity_longitudinal_std_mps <= config.max_velocity_std_mps


def closing_sample(obj, config):
    """(closing speed, std) for the acceleration estimate; None while not known enough."""
    if not velocity_known(obj, config) or not obj.confirmed:
        return None
    return -obj.velocity_longitudinal_mps, obj.velocity_longitudinal_std_mps


def range_sample(obj):
    """(range, sigma) of the measurement that updated the track this frame, or None."""
    if not obj.measured or not obj.confirmed \
            or not math.isfinite(obj.measured_longitudinal_std_m):
        return None
    return (obj.measured_longitudinal_m, obj.measured_longitudinal_std_m, obj.measured_lateral_m,
            obj.measured_lateral_std_m)


def lateral_speed_used(obj, config, speed, std, check_age=True):
    """Lateral velocity for the prediction: 0 unless significant and trustworthy.

    Significant: beyond crossing_significance_sigma of the tracker's estimate and
    crossing_min_lateral_speed_mps. Trustworthy: a track measured in this frame (a
    coasting track's lateral motion is extrapolation of the least reliable monocular
    quantity; on KITTI 0052 a truck beside the path coasted 7 frames at 2 m/s into it)
    and at least crossing_min_track_age_frames old (its velocity rests on more than a few
    jittery detections; on 0052 a split truck track read 4 frames as 2 m/s); without
    `check_age` only the significance and the measurement are tested.
    """
    if not obj.measured or (check_age
                            and obj.age_frames < config.crossing_min_track_age_frames):
        return 0.0
    if abs(speed) < max(config.crossing_min_lateral_speed_mps,
                        config.crossing_significance_sigma * std):
        return 0.0
    return speed


def combine(tracked, fitted, union=True, consistency_sigma=2.0):
    """One (value, sigma) of two estimates of the same quantity.

    The one with the smaller sigma, when the two agree within consistency_sigma of their
    combined sigma. Otherwise both can't be right: for a position (`union`) their union,
    the middle with half the spread plus the larger sigma (on the suite: a track's lateral
    position 0.9 m off at 0.1 m sigma near the camera's near limit); for a rate the
    tracker's (a short fit on heavy-tailed ranges far away can be wild).
    """
    (a, sa), (b, sb) = tracked, fitted
    if not (math.isfinite(b) and math.isfinite(sb)):
        return tracked
    if abs(a - b) <= consistency_sigma * math.hypot(sa, sb):
        return tracked if sa <= sb else fitted
    return (0.5 * (a + b), 0.5 * abs(a - b) + max(sa, sb)) if union else tracked


# A braking lead does not reverse: an onset fit whose closing speed now exceeds the ego
# speed by more than this many of its sigma describes no braking lead (on the suite: three
# heavy-tail size-cue ranges in a row read as a lead 3.7 m ahead braking at 12 m/s^2 while
# backing towards a creeping ego at 28 km/h).
ONSET_PLAUSIBILITY_SIGMA = 2.0


# The onset window's straight line counts as the lead's motion only while the best
# braking onset is below this many sigma (no sign of braking; a chance onset on a steady
# lead reaches about 2.5).
STEADY_MAX_ONSET_Z = 2.0


def braking_onset(fit, ego_speed_mps):
    """Does the fit's braking onset describe a physically possible braking lead?"""
    if not math.isfinite(fit.onset_s):
        return False
    if ego_speed_mps is None:
        return True
    return fit.onset_closing_mps - ONSET_PLAUSIBILITY_SIGMA * fit.onset_closing_std_mps \
        <= ego_speed_mps


def kinematics(obj, accel, config, fit=None, crossing_frames=None, ego_speed_mps=None):
    """Kinematics of one object.

    `accel`: (closing acceleration, std) from the tracked velocity; `fit`: a
    history.RangeFitResult of the track's own range measurements, or None. Each quantity
    comes from whichever of the two is more precise, or their union when they disagree.
    `crossing_frames`: a one-element list with the number of consecutive earlier frames
    in which this track's lateral speed was significant (updated here); the speed is used
    only from `crossing_persistence_frames` on. None: no persistence required.
    `ego_speed_mps` (None: unknown) checks that a braking onset is physically possible.
    """
    gap = (obj.longitudinal_m, obj.longitudinal_std_m)
    closing = (-obj.velocity_longitudinal_mps, obj.velocity_longitudinal_std_mps)
    lateral = (obj.lateral_m, obj.lateral_std_m)
    if not obj.measured and math.isfinite(obj.measured_lateral_m) \
            and abs(obj.measured_lateral_m) > abs(lateral[0]):
        # A coasting track is in the path only if both its extrapolation and its last
        # measurement put it there (on KITTI 0052 a truck beside the path coasted 7 frames
        # into it; in the suite a single 3-sigma lateral outlier did the opposite).
        lateral = obj.measured_lateral_m, lateral[1]
    lateral_speed = (obj.velocity_lateral_mps, obj.velocity_lateral_std_mps)
    if fit is not None:
        gap = combine(gap, (fit.gap_m, fit.gap_std_m))
        limit = config.acceleration_limit_mps2
        if braking_onset(fit, ego_speed_mps):
            # A braking onset beyond onset_sigma (the matched filter): its deceleration,
            # which the tracked closing speed (a constant-velocity filter) only lags behind.
            closing = combine(closing, (fit.onset_closing_mps, fit.onset_closing_std_mps),
                              union=False)
            accel = (max(min(fit.onset_accel_mps2, limit), -limit), fit.onset_accel_std_mps2)
        else:
            closing = combine(closing, (fit.closing_mps, fit.closing_std_mps), union=False)
            if fit.steady is not None and fit.onset_z < STEADY_MAX_ONSET_Z:
                # No sign of braking over the onset window: its straight line is the
                # sharpest gap and closing speed (CCRs 10 km/h: 0.19 instead of 0.54 m/s).
                gap = combine(gap, fit.steady[0])
                closing = combine(closing, fit.steady[1], union=False)
            if math.isfinite(accel[1]):    # not on a track too young for the tracked one
                accel = combine(accel, (max(min(fit.accel_mps2, limit), -limit),
                                        fit.accel_std_mps2), union=False)
        lateral = combine(lateral, (fit.lateral_m, fit.lateral_std_m))
        lateral_speed = combine(lateral_speed, (fit.lateral_speed_mps,
                                                fit.lateral_speed_std_mps), union=False)
    width = obj.width_m if math.isfinite(obj.width_m) else config.class_width_of(obj.class_name)
    significant = lateral_speed_used(obj, config, *lateral_speed, check_age=False)
    speed = significant if obj.age_frames >= config.crossing_min_track_age_frames else 0.0
    if crossing_frames is not None:
        # One test per frame: a 3-sigma lateral speed turns up by chance in about one
        # frame in 700, a run of frames far more rarely (a passed cyclist on the suite).
        # The run counts from the track's first frames: age and persistence are two
        # tests side by side, not one after the other (a crossing cyclist's new track
        # waited 10 + 3 frames).
        crossing_frames[0] = crossing_frames[0] + 1 if significant != 0.0 else 0
        if crossing_frames[0] < config.crossing_persistence_frames:
            speed = 0.0
    return Kinematics(
        gap_m=gap[0], gap_std_m=gap[1], closing_mps=closing[0], closing_std_mps=closing[1],
        accel_mps2=accel[0], accel_std_mps2=accel[1], lateral_m=lateral[0],
        lateral_std_m=lateral[1],
        lateral_speed_mps=speed,
        lateral_speed_std_mps=lateral_speed[1],
        lateral_covariance=obj.lateral_velocity_covariance if fit is None else 0.0,
        corridor_half_width_m=0.5 * (config.ego_width_m + width))


def significant_accel(kin, k, config):
    """Closing acceleration at its k-sigma lower bound; 0 unless significant at all."""
    if not math.isfinite(kin.accel_std_mps2) \
            or kin.accel_mps2 <= config.significance_sigma * kin.accel_std_mps2:
        return 0.0
    return max(kin.accel_mps2 - k * kin.accel_std_mps2, 0.0)


def significant_closing(kin, k, config):
    """Closing speed at its k-sigma lower bound; 0 unless significant at all."""
    if kin.closing_mps <= config.significance_sigma * kin.closing_std_mps:
        return 0.0
    return kin.closing_mps - k * kin.closing_std_mps


def in_path_at_arrival(kin, tti_s, level, k, config):
    """In the path at the arrival, with k-sigma confidence.

    Level 1 of an object crossing (significant lateral velocity) also counts the arrival
    within crossing_tolerance_s (the paper's intersection tolerance): the arrival time of a
    young track rests on a closing speed still settling.
    """
    t = min(tti_s, config.ttc_no_danger_s)
    if level > 0 or kin.lateral_speed_mps == 0.0:
        return kin.in_path(t, k)
    tolerance = config.crossing_tolerance_s
    return any(kin.in_path(max(t + dt, 0.0), k)
               for dt in np.linspace(-tolerance, tolerance, 9))


def level_score(kin, level, ego_speed_mps, vulnerability, config):
    """Score at one level (0-based), with that level's confidence; 0 when not met."""
    k = config.level_confidence_sigma[level]
    gap = kin.gap_m + k * kin.gap_std_m
    closing = significant_closing(kin, k, config)
    accel = significant_accel(kin, k, config)
    if level > 0 and ego_speed_mps is None:
        # Without the ego speed the lead's speed is unknown, so is how long its deceleration
        # can last (a lead stops): levels 2, 3 and EBA rest on the measured gap and closing
        # speed only. (KITTI 0052, camera only, before egomotion is valid: a young track's
        # onset fit read -10 m/s^2 for a lead at 2 m/s 5 m ahead, TTI 0.8 s, level 3.)
        accel = 0.0
    if level > 0 and ego_speed_mps is not None:
        # Levels 2, 3 and EBA ask for braking, and braking removes at most the ego's own
        # speed: an object closing faster comes towards the ego by itself (on the suite's
        # creeping queue, two size-cue ranges 2 sigma short in a row read as a car backing
        # at 2-8 m/s). At a standstill this leaves level 1 only.
        closing = min(closing, ego_speed_mps)
        if closing >= ego_speed_mps:
            accel = 0.0
    tti = time_to_impact_s(gap, closing, accel, ego_speed_mps)
    if not math.isfinite(tti) or not in_path_at_arrival(kin, tti, level, k, config):
        return 0.0
    impact_speed = closing + accel * tti
    if level > 0 and ego_speed_mps is not None:
        impact_speed = min(impact_speed, ego_speed_mps)
    if level > 0 and impact_speed < config.min_closing_speed_mps:
        return 0.0      # an impact this slow is a bump: level 1 at most
    # A short time to impact counts only when avoiding it takes real braking: on KITTI 0052
    # the ego creeps at 2 m/s behind a car 5 m ahead whose closing speed reads up to 1.9 m/s
    # (TTC 2.6 s), which 0.6 m/s^2 after a second's reaction avoids.
    driver = required_deceleration_mps2(gap, closing, accel, config.reaction_time_s,
                                        ego_speed_mps)
    timing = time_score(tti / vulnerability, config) \
        if driver >= config.time_min_deceleration_mps2 else 0.0
    score = max(timing, deceleration_score(gap, closing, accel, ego_speed_mps, config, driver))
    return min(score, LEVEL_TOPS[level])


def standing_still(ego_speed_mps, config):
    return ego_speed_mps is not None and ego_speed_mps <= config.standstill_speed_mps


def headway_score(kin, ego_speed_mps, config):
    """7 (level 1) when following a car in the path closer than headway_warning_s."""
    if config.headway_warning_s <= 0.0 or ego_speed_mps is None \
            or ego_speed_mps < config.headway_min_speed_mps:
        return 0.0
    if not kin.in_path(0.0, config.level_confidence_sigma[0]):
        return 0.0
    return LEVEL_1_DANGER if kin.gap_m / ego_speed_mps < config.headway_warning_s else 0.0


def close_pass_score(obj, kin, tti_s, config):
    """7 (level 1, never more) when a pedestrian or cyclist is passed too close."""
    if obj.class_name not in VULNERABLE_CLASSES or not tti_s <= config.ttc_levels_s[0]:
        return 0.0
    clearance = kin.clearance_at(tti_s)
    return LEVEL_1_DANGER if clearance < config.close_pass_clearance_m else 0.0


def evaluate_object(obj, ego_speed_mps, accel, config, fit=None, crossing_frames=None):
    """ObjectDanger of one object under the default profile.

    `ego_speed_mps`: the ego speed (>= 0), or None when not known. `accel`: (closing
    acceleration, its std) and `fit` (see kinematics) from safedrive_danger.history.
    """
    zone = zone_of(obj, config)
    measured_ahead = obj.measured and obj.measured_longitudinal_m > 0.0
    if zone != ZONE_IGNORED and obj.longitudinal_m <= 0.0 and not measured_ahead:
        # Alongside or behind the bumper: no forward collision. Not while this frame's
        # measurement puts it ahead (on the suite the tracker's estimate of a car 0.5 m
        # ahead overshot to -0.2 m in the last 0.2 s before the impact).
        zone = ZONE_IGNORED
    if zone == ZONE_IGNORED or (not obj.confirmed and not config.use_tentative_tracks):
        return _result(obj, zone, CRITERION_NONE, 0.0, None, math.inf)
    kin = kinematics(obj, accel, config, fit, crossing_frames, ego_speed_mps)
    k1 = config.level_confidence_sigma[0]
    tti = time_to_impact_s(kin.gap_m, significant_closing(kin, k1, config),
                           significant_accel(kin, k1, config), ego_speed_mps)
    proximity = proximity_score(obj, zone, config)
    # Known when the closing speed used is precise enough, the tracker's or the range fit's
    # (on the suite one lateral outlier inflated the tracker's sigma to 5.9 m/s for 0.5 s
    # on the NHTSA stopped lead while the fit had 21.8 +- 3.3 m/s).
    if not (velocity_known(obj, config) or kin.closing_std_mps <= config.max_velocity_std_mps):
        return _result(obj, zone, CRITERION_DISTANCE, proximity, kin, tti)
    vulnerability = config.vulnerability_of(obj.class_name)
    levels = [level_score(kin, level, ego_speed_mps, vulnerability, config)
              for level in range(len(LEVEL_TOPS))]
    danger = max(levels)
    if standing_still(ego_speed_mps, config):
        danger = min(danger, LEVEL_TOPS[0])
    danger = max(danger, proximity, headway_score(kin, ego_speed_mps, config))
    pass_score = close_pass_score(obj, kin, tti, config)
    if max(levels) > 0.0:
        criterion = CRITERION_TIME_TO_COLLISION if zone == ZONE_DANGER \
            else CRITERION_INTERSECTION
    elif pass_score > danger:
        criterion, danger = CRITERION_DISTANCE, pass_score
    else:
        criterion = CRITERION_TIME_TO_COLLISION if zone == ZONE_DANGER \
            else CRITERION_DISTANCE
    return _result(obj, zone, criterion, danger, kin, tti)


def _result(obj, zone, criterion, danger, kin, tti_s):
    danger = cap(danger)
    result = ObjectDanger(
        track_id=obj.track_id, class_name=obj.class_name, zone=zone, criterion=criterion,
        danger=danger, haptic_level=haptic_level(danger), longitudinal_m=obj.longitudinal_m,
        lateral_m=obj.lateral_m, ttc_s=_range_over_closing(obj), time_to_impact_s=tti_s)
    if kin is not None:
        horizon = tti_s if math.isfinite(tti_s) else 0.0
        result.in_path = math.isfinite(tti_s) and kin.in_path(horizon, 0.0)   # nominal
        result.lateral_clearance_m = kin.clearance_at(horizon)
        result.closing_speed_mps = kin.closing_mps
        result.closing_speed_std_mps = kin.closing_std_mps
        result.acceleration_longitudinal_mps2 = -kin.accel_mps2 \
            if math.isfinite(kin.accel_std_mps2) else 0.0
    return result


def _range_over_closing(obj):
    closing = -obj.velocity_longitudinal_mps
    return max(obj.longitudinal_m, 0.0) / closing if closing > 0.0 else math.inf
