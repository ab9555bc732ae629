# SPDX-License-Identifier: Apache-2.0
"""The paper's danger evaluation (profile `paper`), without the authors' three defects.

Per object, by zone (|lateral|: danger < 2 m, attention < 5 m, safe < 10 m):
- danger zone: D = remap(s - x, -10, 10, 0, 10) * vul, s = v t_r + v^2 / (2 mu g);
- attention zone: D = (10 - remap(e, 0, 50, 0, 10)) * vul * 0.8, e = hypot(x, y), where e
  is multiplied by |t_c - x / v| when the object crosses towards the path with t_c < 3 s
  and |t_c - x / v| < 1 s (the intersection criterion);
- safe zone: D = (10 - remap(e, 5, 50, 0, 10)) * vul * 0.5.
As the authors' code runs it: zone edges belong to the inner zone (abs(y) <= 2 m is the
danger zone, `paper_inclusive_zone_edges`), D is rounded to 0.1 before its level is chosen
(`paper_round_danger`), and objects farther than 50 m ahead or 10 m aside are ignored
(`paper_max_longitudinal_m`, the safe zone's outer edge).
Defects not copied: the crossing time has the right sign on both sides; a standing ego car
(v = 0) means "never arrives" instead of a division by zero; no second tracker update.
"""
import math

from safedrive_danger.common import (cap, crossing_time_s, distance_score, longitudinal_ttc_s,
                                     ObjectDanger, remap, zone_coefficient, zone_of)
from safedrive_danger.levels import (CRITERION_DISTANCE, CRITERION_INTERSECTION,
                                     CRITERION_NONE, CRITERION_STOPPING_DISTANCE,
                                     haptic_level, ZONE_ATTENTION, ZONE_DANGER, ZONE_IGNORED)


# Criteria a missing ego speed skips (Danger.skipped_criteria): both need v.
SKIPPED_WITHOUT_EGO_SPEED = (
    'stopping_distance: no ego speed (danger zone objects get D = 0)',
    'intersection: no ego speed (arrival time x / v)')


def stopping_distance_m(speed_mps, config):
    """s = v t_r + v^2 / (2 mu g): reaction distance plus braking distance [m]."""
    v = max(speed_mps, 0.0)
    return v * config.reaction_time_s + v * v / (
        2.0 * config.friction_coefficient * config.gravity_mps2)


def arrival_time_s(longitudinal_m, ego_speed_mps):
    """x / v: when the ego car reaches the object's distance; +inf when standing still."""
    if ego_speed_mps <= 0.0:
        return math.inf
    return longitudinal_m / ego_speed_mps


def intersection_factor(obj, ego_speed_mps, config):
    """|t_c - x / v| when the intersection criterion applies, else None."""
    t_c = crossing_time_s(obj)
    if not t_c < config.crossing_horizon_s:
        return None
    if ego_speed_mps is None:
        return None
    mismatch = abs(t_c - arrival_time_s(obj.longitudinal_m, ego_speed_mps))
    return mismatch if mismatch < config.crossing_tolerance_s else None


def evaluate_object(obj, ego_speed_mps, config):
    """ObjectDanger of one object under the paper profile."""
    zone = zone_of(obj, config, inclusive=config.paper_inclusive_zone_edges)
    if obj.longitudinal_m > config.paper_max_longitudinal_m:
        zone = ZONE_IGNORED          # the authors' pipeline drops objects beyond 50 m
    vulnerability = config.vulnerability_of(obj.class_name)
    criterion, danger = CRITERION_NONE, 0.0
    if zone == ZONE_DANGER and ego_speed_mps is None:
        pass                      # skipped: no stopping distance without the ego speed
    elif zone == ZONE_DANGER:
        criterion = CRITERION_STOPPING_DISTANCE
        margin = config.stopping_margin_m
        slack = stopping_distance_m(ego_speed_mps, config) - obj.longitudinal_m
        danger = remap(slack, -margin, margin, 0.0, 10.0) * vulnerability \
            * config.zone_coefficient_danger
    elif zone != ZONE_IGNORED:
        criterion = CRITERION_DISTANCE
        distance = math.hypot(obj.longitudinal_m, obj.lateral_m)
        if zone == ZONE_ATTENTION:
            factor = intersection_factor(obj, ego_speed_mps, config)
            if factor is not None:
                criterion, distance = CRITERION_INTERSECTION, distance * factor
        danger = distance_score(distance, zone, config) * vulnerability \
            * zone_coefficient(zone, config)
    danger = cap(danger)
    if config.paper_round_danger:
        danger = round(danger, 1)    # the notebook rounds D before choosing the level
    return ObjectDanger(
        track_id=obj.track_id, class_name=obj.class_name, zone=zone, criterion=criterion,
        danger=danger, haptic_level=haptic_level(danger), longitudinal_m=obj.longitudinal_m,
        lateral_m=obj.lateral_m, ttc_s=longitudinal_ttc_s(obj))
