# SPDX-License-Identifier: Apache-2.0
"""Danger of a frame: every tracked object through the chosen profile, then the frame.

    evaluator = DangerEvaluator(DangerConfig(profile='default').validate())
    frame = evaluator.evaluate(stamp_s, ego_speed_mps, [TrackedObject(...), ...])
    frame.max_danger, frame.haptic_level, frame.max_danger_track_id, frame.objects

`ego_speed_mps` None (or not finite): no usable ego speed. The frame is still evaluated
with what relative motion allows, and frame.skipped_criteria names what was left out.
Stateful (closing acceleration per track, level hysteresis): call reset() when the input
jumps (stale inputs, stamps going backwards). Pure numpy, no rclpy.
"""
from dataclasses import dataclass, field
import math

from safedrive_danger import fcw, paper
from safedrive_danger.common import TrackedObject  # noqa: F401  (part of the API)
from safedrive_danger.history import ClosingAcceleration, RangeFit
from safedrive_danger.hysteresis import LevelHysteresis
from safedrive_danger.levels import haptic_level


@dataclass
class FrameDanger:
    objects: list = field(default_factory=list)   # list[ObjectDanger], input order
    max_danger: float = 0.0
    max_danger_track_id: int = 0                  # 0 when there is no object
    raw_level: int = 0                            # Table 3 level of max_danger
    haptic_level: int = 0                         # after hysteresis (default profile)
    ego_speed_valid: bool = True
    skipped_criteria: list = field(default_factory=list)   # "name: reason"


class DangerEvaluator:
    def __init__(self, config):
        self.config = config
        self._acceleration = ClosingAcceleration(
            config.acceleration_window_s, config.acceleration_noise_floor_mps2,
            config.acceleration_limit_mps2)
        self._range_fit = RangeFit(config.range_fit_window_s,
                                   onset_window_s=config.onset_window_s,
                                   onset_sigma=config.onset_sigma,
                                   min_noise_share=config.range_fit_min_noise_share)
        self._crossing_frames = {}     # track id -> [frames with a significant lateral speed]
        self._hysteresis = LevelHysteresis(config.min_on_time_s, config.hysteresis_danger)
        self._last_stamp_s = None

    def reset(self):
        self._acceleration.reset()
        self._range_fit.reset()
        self._crossing_frames.clear()
        self._hysteresis.reset()
        self._last_stamp_s = None

    def evaluate(self, stamp_s, ego_speed_mps, objects):
        if self._last_stamp_s is not None and stamp_s < self._last_stamp_s:
            self.reset()
        self._last_stamp_s = stamp_s
        ego_valid = ego_speed_mps is not None and math.isfinite(ego_speed_mps)
        # Reversing or standing still: no forward motion (odometry noise can be negative).
        ego_speed = max(ego_speed_mps, 0.0) if ego_valid else None
        if self.config.paper:
            results = [paper.evaluate_object(obj, ego_speed, self.config) for obj in objects]
            skipped = [] if ego_valid else list(paper.SKIPPED_WITHOUT_EGO_SPEED)
        else:
            accelerations = self._acceleration.update(
                stamp_s, {obj.track_id: fcw.closing_sample(obj, self.config)
                          for obj in objects})
            fits = self._range_fit.update(
                stamp_s, {obj.track_id: fcw.range_sample(obj) for obj in objects})
            self._crossing_frames = {obj.track_id: self._crossing_frames.get(obj.track_id, [0])
                                     for obj in objects}
            results = [fcw.evaluate_object(obj, ego_speed, accelerations[obj.track_id],
                                           self.config, fits[obj.track_id],
                                           self._crossing_frames[obj.track_id])
                       for obj in objects]
            skipped = [] if ego_valid else list(fcw.SKIPPED_WITHOUT_EGO_SPEED)
        frame = FrameDanger(objects=results, ego_speed_valid=ego_valid,
                            skipped_criteria=skipped)
        if results and max(r.danger for r in results) > 0.0:
            worst = max(results, key=lambda r: r.danger)
            frame.max_danger, frame.max_danger_track_id = worst.danger, worst.track_id
        frame.raw_level = haptic_level(frame.max_danger)
        frame.haptic_level = frame.raw_level if self.config.paper else \
            self._hysteresis.update(stamp_s, frame.max_danger)
        return frame
