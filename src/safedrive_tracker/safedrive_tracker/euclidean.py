# SPDX-License-Identifier: Apache-2.0
"""The paper's tracker (Starna & Guercio), kept for comparison.

Each detection joins the first stored object (in order of creation) that lies within
`euclidean_longitudinal_gate_m` (6 m) longitudinally and `euclidean_lateral_gate_m` (1 m)
laterally of the object's last position, else it becomes a new object; an object unseen
for `max_missed_frames` (3) frames is purged. No prediction, no class check. Velocity is
the difference of the last two positions divided by the real time between their stamps
(the paper divides by a hard-coded 0.1 s). Two deliberate differences from the paper's
code: a stored object takes at most one detection per frame, and the velocity uses stamps.
"""
from dataclasses import dataclass

import numpy as np

from safedrive_tracker.core import (
    class_size, measurement_std, STATE_COASTING, STATE_CONFIRMED, TrackerBase, TrackEstimate)


@dataclass
class _StoredObject:
    id: int
    class_name: str
    longitudinal_m: float
    lateral_m: float
    stamp_s: float
    last_measurement: object
    velocity_longitudinal_mps: float = 0.0
    velocity_lateral_mps: float = 0.0
    dt_s: float = 0.0          # time between the two positions the velocity came from
    age_frames: int = 0
    missed_frames: int = 0


class EuclideanTracker(TrackerBase):

    def _clear(self):
        self._objects = []

    def _step(self, dt, stamp_s, measurements, ego_speed_mps, new_stamp):
        cfg = self.config
        # Frames are counted by stamps: a message repeating the last stamp is the same
        # frame (objects updated in it take nothing more from it).
        seen = [] if new_stamp else [s for s in self._objects if s.stamp_s == stamp_s]
        claimed = {s.id for s in seen}
        for stored in self._objects:
            if new_stamp:
                stored.age_frames += 1
                stored.missed_frames += 1
        for measurement in measurements:
            if any(abs(measurement.longitudinal_m - s.longitudinal_m)
                   < cfg.euclidean_longitudinal_gate_m
                   and abs(measurement.lateral_m - s.lateral_m) < cfg.euclidean_lateral_gate_m
                   for s in seen):
                continue          # seen in this frame already
            match = next((s for s in self._objects if s.id not in claimed
                          and abs(measurement.longitudinal_m - s.longitudinal_m)
                          < cfg.euclidean_longitudinal_gate_m
                          and abs(measurement.lateral_m - s.lateral_m)
                          < cfg.euclidean_lateral_gate_m), None)
            if match is None:
                match = _StoredObject(self._new_id(), measurement.class_name,
                                      measurement.longitudinal_m, measurement.lateral_m,
                                      stamp_s, measurement)
                self._objects.append(match)
            else:
                elapsed = stamp_s - match.stamp_s
                if elapsed > 0.0:
                    match.velocity_longitudinal_mps = (
                        measurement.longitudinal_m - match.longitudinal_m) / elapsed
                    match.velocity_lateral_mps = (
                        measurement.lateral_m - match.lateral_m) / elapsed
                    match.dt_s = elapsed
                match.longitudinal_m = measurement.longitudinal_m
                match.lateral_m = measurement.lateral_m
                match.class_name = measurement.class_name
                match.stamp_s = stamp_s
                match.last_measurement = measurement
            match.missed_frames = 0
            claimed.add(match.id)
        limit = cfg.missed_frames_limit()
        self._objects = [s for s in self._objects if s.missed_frames < limit]
        return [self._estimate(s, ego_speed_mps) for s in self._objects]

    def _estimate(self, stored, ego_speed_mps):
        # Uncertainty the method does not track itself, from the measurement noise model:
        # a difference of two positions has sqrt(2) times their std.
        sigma_long, sigma_lat = measurement_std(
            self.config, stored.longitudinal_m, stored.lateral_m)
        if stored.dt_s > 0.0:
            v_std = np.sqrt(2.0) * np.array([sigma_long, sigma_lat]) / stored.dt_s
        else:
            v_std = np.array([np.inf, np.inf])   # seen once: velocity unknown
        ego_known = ego_speed_mps is not None
        vx, vy = stored.velocity_longitudinal_mps, stored.velocity_lateral_mps
        length, width, _ = class_size(stored.class_name)
        covariance = np.diag([sigma_long ** 2, sigma_lat ** 2, v_std[0] ** 2, v_std[1] ** 2])
        return TrackEstimate(
            id=stored.id, class_name=stored.class_name,
            state=STATE_CONFIRMED if stored.missed_frames == 0 else STATE_COASTING,
            longitudinal_m=stored.longitudinal_m, lateral_m=stored.lateral_m,
            velocity_longitudinal_mps=vx, velocity_lateral_mps=vy,
            position_std_m=float(max(sigma_long, sigma_lat)),
            velocity_longitudinal_std_mps=float(v_std[0]),
            velocity_lateral_std_mps=float(v_std[1]),
            absolute_velocity_valid=ego_known,
            absolute_velocity_longitudinal_mps=vx + ego_speed_mps if ego_known else 0.0,
            absolute_velocity_lateral_mps=vy if ego_known else 0.0,
            age_frames=stored.age_frames, missed_frames=stored.missed_frames,
            last_measurement=stored.last_measurement,
            longitudinal_std_m=float(sigma_long), lateral_std_m=float(sigma_lat),
            covariance=tuple(float(v) for v in covariance.ravel()),
            length_m=length, width_m=width)
