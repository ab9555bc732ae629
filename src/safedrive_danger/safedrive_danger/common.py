# SPDX-License-Identifier: Apache-2.0
"""Pieces both profiles share: remap, zones, the object a danger is computed for."""
from dataclasses import dataclass
import math

import numpy as np
from safedrive_common.scenarios import (STATUS_ABOVE_HORIZON, STATUS_BEYOND_MAX_RANGE,
                                        STATUS_INVALID_BOX)
from safedrive_danger.levels import (MAX_DANGER, ZONE_ATTENTION, ZONE_DANGER, ZONE_IGNORED,
                                     ZONE_SAFE)


@dataclass
class TrackedObject:
    """What the danger evaluation reads of one track (names as in safedrive_msgs/Track)."""

    track_id: int
    class_name: str
    longitudinal_m: float
    lateral_m: float
    velocity_longitudinal_mps: float = 0.0   # relative; negative = closing in
    velocity_lateral_mps: float = 0.0        # relative; positive = moving left
    velocity_longitudinal_std_mps: float = 0.0   # 1-sigma, from the tracker
    velocity_lateral_std_mps: float = 0.0
    confirmed: bool = True                   # False for tentative tracks
    measured: bool = True                    # False while the track coasts (missed)
    measured_lateral_m: float = math.nan     # lateral of the last measurement; nan: unknown
    age_frames: int = 1_000_000              # frames since the track was born
    range_trusted: bool = True               # False when the ranging status says so
    longitudinal_std_m: float = 0.0          # 1-sigma of the position; 0: unknown
    lateral_std_m: float = 0.0
    lateral_velocity_covariance: float = 0.0  # cov(lateral, lateral velocity) [m^2/s]
    width_m: float = math.nan                # object width; nan: the class prior
    measured_longitudinal_m: float = math.nan   # range of the last measurement
    measured_longitudinal_std_m: float = math.nan   # its sigma as ranging reports it
    measured_lateral_std_m: float = math.nan


def _covariance(track):
    """4x4 state covariance (x, y, vx, vy) of a track, or None when absent or all zero."""
    values = getattr(track, 'covariance', None)
    if values is None:
        return None
    matrix = np.asarray(values, dtype=float)
    if matrix.size != 16 or not np.all(np.isfinite(matrix)) or not np.any(matrix):
        return None     # the tracker does not fill it (yet): the std fields are used
    return matrix.reshape(4, 4)


def _positive(value):
    value = float(value)
    return value if math.isfinite(value) and value > 0.0 else 0.0


# Ranging statuses whose distance cannot be used (CUT_OFF_BOTTOM is an upper bound: kept).
UNTRUSTED_STATUSES = (STATUS_ABOVE_HORIZON, STATUS_BEYOND_MAX_RANGE, STATUS_INVALID_BOX)
STATE_TENTATIVE = 0     # safedrive_msgs/Track STATE_TENTATIVE
STATE_COASTING = 2      # safedrive_msgs/Track STATE_COASTING


def from_track(track):
    """TrackedObject from a safedrive_msgs/Track or a safedrive_tracker TrackEstimate.

    Both have the same field names, so the node and the scenario suite share this. The
    uncertainties come from the covariance when the tracker fills it, else from the std
    fields (position_std_m for both axes when the per-axis ones are missing or 0).
    """
    last = getattr(track, 'last_measurement', None)
    status = getattr(last, 'status', 0)
    position_std = _positive(getattr(track, 'position_std_m', 0.0))
    longitudinal_std = _positive(getattr(track, 'longitudinal_std_m', 0.0)) or position_std
    lateral_std = _positive(getattr(track, 'lateral_std_m', 0.0)) or position_std
    velocity_std = (float(track.velocity_longitudinal_std_mps),
                    float(track.velocity_lateral_std_mps))
    lateral_cross = 0.0
    covariance = _covariance(track)
    if covariance is not None:
        std = np.sqrt(np.clip(np.diag(covariance), 0.0, None))
        longitudinal_std, lateral_std = float(std[0]), float(std[1])
        # The published velocity std may be inflated on purpose (tracker consistency
        # check): never trust the covariance for less than the std field says.
        velocity_std = (max(velocity_std[0], float(std[2])),
                        max(velocity_std[1], float(std[3])))
        lateral_cross = float(covariance[1, 3])
    width = float(getattr(track, 'width_m', math.nan) or math.nan)
    measured_std = float(getattr(last, 'longitudinal_std_m', math.nan) or math.nan)
    if not (math.isfinite(measured_std) and measured_std > 0.0) \
            or int(status) in UNTRUSTED_STATUSES:
        measured_std = math.nan        # no sigma given, or a range not to be used
    return TrackedObject(
        track_id=int(track.id), class_name=str(track.class_name),
        longitudinal_m=float(track.longitudinal_m), lateral_m=float(track.lateral_m),
        velocity_longitudinal_mps=float(track.velocity_longitudinal_mps),
        velocity_lateral_mps=float(track.velocity_lateral_mps),
        velocity_longitudinal_std_mps=velocity_std[0],
        velocity_lateral_std_mps=velocity_std[1],
        confirmed=int(track.state) != STATE_TENTATIVE,
        measured=int(track.state) != STATE_COASTING,
        measured_lateral_m=float(getattr(last, 'lateral_m', math.nan)),
        age_frames=int(track.age_frames),
        range_trusted=int(status) not in UNTRUSTED_STATUSES,
        longitudinal_std_m=longitudinal_std, lateral_std_m=lateral_std,
        lateral_velocity_covariance=lateral_cross,
        width_m=width if math.isfinite(width) and width > 0.0 else math.nan,
        measured_longitudinal_m=float(getattr(last, 'longitudinal_m', math.nan)),
        measured_longitudinal_std_m=measured_std,
        measured_lateral_std_m=_positive(getattr(last, 'lateral_std_m', 0.0)) or math.nan)


@dataclass
class ObjectDanger:
    """Result for one object (fields of safedrive_msgs/DangerObject)."""

    track_id: int
    class_name: str
    zone: int
    criterion: int
    danger: float
    haptic_level: int
    longitudinal_m: float
    lateral_m: float
    ttc_s: float
    in_path: bool = False
    lateral_clearance_m: float = math.inf
    closing_speed_mps: float = 0.0
    closing_speed_std_mps: float = 0.0
    acceleration_longitudinal_mps2: float = 0.0
    time_to_impact_s: float = math.inf


def remap(x, a, b, c, d):
    """Clamp x to [a, b] and map it linearly onto [c, d] (the paper's remap)."""
    x = min(max(x, a), b)
    return c + (x - a) * (d - c) / (b - a)


def cap(danger):
    return min(max(danger, 0.0), MAX_DANGER)


def zone_of(obj, config, inclusive=False):
    """Zone by |lateral|; untrustworthy or non-finite positions are ignored.

    `inclusive`: a zone includes its outer edge (abs(y) <= 2 m, ...), as the authors'
    code has it (paper profile); else it excludes it.
    """
    values = (obj.longitudinal_m, obj.lateral_m, obj.velocity_longitudinal_mps,
              obj.velocity_lateral_mps)
    if not obj.range_trusted or not all(math.isfinite(v) for v in values):
        return ZONE_IGNORED
    lateral = abs(obj.lateral_m)
    inside = (lambda edge: lateral <= edge) if inclusive else (lambda edge: lateral < edge)
    if inside(config.danger_zone_half_width_m):
        return ZONE_DANGER
    if inside(config.attention_zone_half_width_m):
        return ZONE_ATTENTION
    if inside(config.safe_zone_half_width_m):
        return ZONE_SAFE
    return ZONE_IGNORED


def zone_coefficient(zone, config):
    return {ZONE_DANGER: config.zone_coefficient_danger,
            ZONE_ATTENTION: config.zone_coefficient_attention,
            ZONE_SAFE: config.zone_coefficient_safe}.get(zone, 0.0)


def distance_score(distance_m, zone, config):
    """Paper attention/safe zone: 10 - remap(e, near, far, 0, 10) (before the weights)."""
    near, far = (config.safe_distance_range_m if zone == ZONE_SAFE
                 else config.attention_distance_range_m)
    return 10.0 - remap(distance_m, near, far, 0.0, 10.0)


def longitudinal_ttc_s(obj):
    """Range / closing speed; +inf when not closing in."""
    closing = -obj.velocity_longitudinal_mps
    if closing <= 0.0:
        return math.inf
    return max(obj.longitudinal_m, 0.0) / closing


def crossing_time_s(obj, min_speed_mps=0.0):
    """Time for the object to reach the ego path centre line (lateral 0) [s].

    +inf unless it moves towards the centre line faster than `min_speed_mps`. The sign is
    right on both sides (the authors' code had it always negative on the right).
    """
    lateral, speed = obj.lateral_m, obj.velocity_lateral_mps
    towards = -speed if lateral > 0.0 else speed     # speed towards the centre line
    if towards <= max(min_speed_mps, 0.0):
        return math.inf
    return abs(lateral) / towards
