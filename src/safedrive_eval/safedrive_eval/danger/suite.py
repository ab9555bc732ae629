# SPDX-License-Identifier: Apache-2.0
"""Closed-loop scenario suite: truth -> noisy ranging -> tracker -> danger, at 10 Hz.

Per run the same noisy measurements go through the default tracker (safedrive_tracker)
once, and its tracks through both danger profiles. What is measured per run:
- the TTC (range / closing speed of the target at that instant, from the truth) at the
  first haptic warning (level >= 1), at the first level 3 and at the first EBA request;
- for crossings the time from the first warning to the ego reaching the crossing point;
  for CCRb the time from the target's brake onset to the first warning;
- for collisions the time from the first warning to the impact (the time to impact of the
  truth, with every acceleration: what NHTSA's decelerating-lead test and the braking
  leads are judged on);
- the number of warnings (rises from no warning to level >= 1) and the highest level;
- the impact speed without braking and with the ego braking at mu*g from the EBA request
  plus the brake latency (truth re-simulated; the warning timing is judged without it);
- the CPU time (time.process_time) of the danger core alone, per frame.
"""
from dataclasses import dataclass, fields
import math
import time

import numpy as np
from safedrive_common.scenarios import measure, NoiseModel
from safedrive_danger.common import from_track
from safedrive_danger.config import DangerConfig
from safedrive_danger.core import DangerEvaluator
from safedrive_danger.levels import LEVEL_1, LEVEL_3, LEVEL_EBA
from safedrive_eval.danger.ncap import TARGET_ID
from safedrive_tracker.core import make_tracker, TrackerConfig


@dataclass
class RunResult:
    scenario: str
    group: str
    profile: str
    seed: int
    collision: bool
    impact_s: float = math.nan
    first_warning_s: float = math.nan
    ttc_first_warning_s: float = math.nan
    ttc_level3_s: float = math.nan
    ttc_eba_s: float = math.nan
    eba_s: float = math.nan
    warnings: int = 0
    max_level: int = 0
    warning_before_impact_s: float = math.nan   # impact time - first warning
    lead_before_crossing_s: float = math.nan    # crossing point time - first warning
    delay_after_brake_s: float = math.nan       # first warning - target brake onset
    level2_after_brake_s: float = math.nan      # first level >= 2 at or after the onset
    impact_speed_mps: float = math.nan
    impact_speed_with_eba_mps: float = math.nan
    danger_cpu_s: float = 0.0                   # time.process_time of the danger core
    frames: int = 0


def target_ttc_s(frame):
    for truth in frame.objects:
        if truth.track_id == TARGET_ID:
            closing = -truth.velocity_longitudinal_mps
            return truth.longitudinal_m / closing if closing > 0.0 else math.inf
    return math.nan


def default_noise():
    """The measured ranging noise (safedrive_common.scenarios.MEASURED_LABEL_BOX_ERRORS)."""
    return NoiseModel.measured()


# The tracker's own measurement-noise law, set to issue 12's label-box RMSE per band
# (sigma = max(hypot(k d^2, f d), min): 0.5, 1.2, 2.2, 3.4, 5.0 m at 5-45 m; lateral
# 0.70 m). The tracker takes each measurement's own sigma (issue 16), and every simulated
# measurement carries one, so this law is only the fallback for a measurement without.
# Fields the tracker does not have are skipped.
MATCHED_TRACKER_NOISE = {'longitudinal_std_per_m2': 0.0018,
                         'longitudinal_std_fraction': 0.075,
                         'longitudinal_std_min_m': 0.5,
                         'lateral_std_near_m': 0.70, 'lateral_std_far_m': 0.70}


def tracker_config_for(noise):
    """The default TrackerConfig, its noise law matched to a measured noise model."""
    if not noise.banded:
        return TrackerConfig()
    names = {f.name for f in fields(TrackerConfig)}
    return TrackerConfig(**{k: v for k, v in MATCHED_TRACKER_NOISE.items() if k in names})


def track_scenario(scenario, seed, noise=None, tracker_config=None):
    """Tracks per frame for one noise draw (the default tracker)."""
    rng = np.random.default_rng(seed)
    noise = noise or default_noise()
    measurements = measure(scenario, noise, rng)
    tracker = make_tracker(tracker_config or tracker_config_for(noise))
    return [tracker.update(frame.t_s, frame_measurements, frame.ego_speed_mps)
            for frame, frame_measurements in zip(scenario.frames, measurements)]


def levels_over_time(scenario, tracks_per_frame, config):
    evaluator = DangerEvaluator(config)
    return [evaluator.evaluate(frame.t_s, frame.ego_speed_mps,
                               [from_track(e) for e in estimates]).haptic_level
            for frame, estimates in zip(scenario.frames, tracks_per_frame)]


def _first(levels, minimum):
    return next((i for i, level in enumerate(levels) if level >= minimum), None)


def impact_speed_mps(spec, scenario, ego_axis):
    """Closing speed of the target at impact [m/s] (nan when there is none)."""
    impact_s = scenario.events.get('impact_s')
    if impact_s is None:
        return math.nan
    target = next(a for a in spec.actors if a.track_id == TARGET_ID)
    _, ego_speed = ego_axis.sample([impact_s])
    _, target_speed = target.x.sample([impact_s])
    return float(max(ego_speed[0] - target_speed[0], 0.0))


def evaluate_run(spec, scenario, tracks_per_frame, config, seed, eba_deceleration_mps2):
    started = time.process_time()
    levels = levels_over_time(scenario, tracks_per_frame, config)
    cpu_s = time.process_time() - started
    times = [frame.t_s for frame in scenario.frames]
    result = RunResult(scenario=spec.name, group=spec.group, profile=config.profile,
                       seed=seed, collision=scenario.collision,
                       impact_s=scenario.events.get('impact_s', math.nan),
                       max_level=max(levels, default=0), danger_cpu_s=cpu_s,
                       frames=len(levels))
    result.warnings = sum(1 for before, now in zip([0] + levels, levels)
                          if before < LEVEL_1 <= now)
    first, level3, eba = (_first(levels, m) for m in (LEVEL_1, LEVEL_3, LEVEL_EBA))
    if first is not None:
        result.first_warning_s = times[first]
        result.ttc_first_warning_s = target_ttc_s(scenario.frames[first])
        if scenario.collision:
            result.warning_before_impact_s = result.impact_s - times[first]
        if 'crossing_point_s' in spec.events:
            result.lead_before_crossing_s = spec.events['crossing_point_s'] - times[first]
        if 'brake_start_s' in spec.events:
            result.delay_after_brake_s = times[first] - spec.events['brake_start_s']
    if 'brake_start_s' in spec.events:
        onset = spec.events['brake_start_s']
        rise = next((t for t, level in zip(times, levels) if t >= onset - 1e-9 and level >= 2),
                    None)
        if rise is not None:
            result.level2_after_brake_s = rise - onset
    if level3 is not None:
        result.ttc_level3_s = target_ttc_s(scenario.frames[level3])
    if eba is not None:
        result.eba_s = times[eba]
        result.ttc_eba_s = target_ttc_s(scenario.frames[eba])
    if scenario.collision:
        result.impact_speed_mps = impact_speed_mps(spec, scenario, spec.ego_axis())
        result.impact_speed_with_eba_mps = result.impact_speed_mps
        if eba is not None:
            brake = (times[eba] + config.brake_latency_s, eba_deceleration_mps2)
            braked = spec.simulate(*brake)
            result.impact_speed_with_eba_mps = impact_speed_mps(
                spec, braked, spec.ego_axis(*brake)) if braked.collision else 0.0
    return result


def run_suite(specs, seeds, profiles=('default', 'paper'), configs=None, noise=None):
    """RunResults of every spec x seed x profile; tracks are shared by the profiles."""
    configs = configs or {p: DangerConfig(profile=p).validate() for p in profiles}
    noise = noise or default_noise()
    results = []
    for spec in specs:
        scenario = spec.simulate()
        for seed in seeds:
            tracks = track_scenario(scenario, seed, noise)
            for profile in profiles:
                config = configs[profile]
                brake = config.friction_coefficient * config.gravity_mps2
                results.append(evaluate_run(spec, scenario, tracks, config, seed, brake))
    return results
