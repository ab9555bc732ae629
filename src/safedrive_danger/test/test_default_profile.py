# SPDX-License-Identifier: Apache-2.0
"""The default profile: uncertainty-aware TTC, required deceleration and in-path test."""
import math

import numpy as np
import pytest

from safedrive_danger.common import from_track, TrackedObject
from safedrive_danger.config import DangerConfig
from safedrive_danger.core import DangerEvaluator
from safedrive_danger.fcw import (evaluate_object, required_deceleration_mps2,
                                  SKIPPED_WITHOUT_EGO_SPEED, time_score, time_to_impact_s)
from safedrive_danger.levels import (CRITERION_DISTANCE, CRITERION_INTERSECTION,
                                     CRITERION_NONE, CRITERION_TIME_TO_COLLISION, LEVEL_1,
                                     LEVEL_EBA, LEVEL_NONE, ZONE_IGNORED)

CONFIG = DangerConfig().validate()
KNOWN = (0.0, math.inf)        # no acceleration estimate yet


def obj(gap, closing, lateral=0.0, cls='Car', gap_std=0.2, closing_std=0.3, lateral_std=0.2,
        **kw):
    return TrackedObject(1, cls, gap, lateral, velocity_longitudinal_mps=-closing,
                         velocity_longitudinal_std_mps=closing_std, longitudinal_std_m=gap_std,
                         lateral_std_m=lateral_std, **kw)


def evaluate(o, ego, accel=KNOWN, config=CONFIG):
    return evaluate_object(o, ego, accel, config)


def test_time_to_impact_constant_speed_and_braking_lead():
    assert time_to_impact_s(20.0, 10.0) == pytest.approx(2.0)
    assert time_to_impact_s(20.0, 0.0) == math.inf
    assert time_to_impact_s(20.0, -3.0) == math.inf
    assert time_to_impact_s(16.0, 2.0, 6.0) == pytest.approx(2.0)    # 2 t + 3 t^2 = 16
    assert time_to_impact_s(20.0, 10.0, -5.0) == pytest.approx(2.0)  # never lengthened
    assert time_to_impact_s(-1.0, 10.0) == 0.0
    # 50 km/h lead braking at 6 m/s^2 from 30 m: it stops after 2.31 s and 16.1 m, the
    # ego (not braking) reaches it at (30 + 16.1) / 13.9 = 3.32 s.
    assert time_to_impact_s(30.0, 0.0, 6.0, ego_speed_mps=13.89) == pytest.approx(
        (30.0 + 13.89 ** 2 / 12.0) / 13.89, rel=1e-6)
    # Without the ego speed the lead is assumed to go on braking: sqrt(2 * 30 / 6).
    assert time_to_impact_s(30.0, 0.0, 6.0) == pytest.approx(math.sqrt(10.0))


def test_required_deceleration():
    assert required_deceleration_mps2(25.0, 10.0, 0.0, 0.0) == pytest.approx(2.0)
    assert required_deceleration_mps2(25.0, 10.0, 0.0, 1.0) == pytest.approx(100.0 / 30.0)
    assert required_deceleration_mps2(25.0, 10.0, 2.0, 0.0) == pytest.approx(4.0)
    assert required_deceleration_mps2(5.0, 10.0, 0.0, 1.0) == math.inf
    assert required_deceleration_mps2(25.0, -1.0, 0.0, 1.0) == 0.0
    # A lead that stops first: the ego must stop behind its stopping point.
    v, a = 13.89, 6.0
    assert required_deceleration_mps2(30.0, 0.0, a, 0.0, ego_speed_mps=v) == pytest.approx(
        v * v / (2.0 * (30.0 + v * v / (2.0 * a))))


def test_time_score_hits_the_table_at_the_configured_times():
    l1, l2, l3, eba = CONFIG.ttc_levels_s
    assert [time_score(t, CONFIG) for t in (l1, l2, l3, eba)] == pytest.approx(
        [7.0, 8.0, 9.0, 10.0])
    assert time_score(CONFIG.ttc_no_danger_s, CONFIG) == 0.0
    assert time_score(math.inf, CONFIG) == 0.0


def test_stationary_car_ahead_levels_follow_time_to_impact():
    speed = 8.0
    assert evaluate(obj(8.0 * 4.0, speed), speed).haptic_level == LEVEL_NONE
    warn = evaluate(obj(8.0 * 2.8, speed), speed)
    assert warn.haptic_level == LEVEL_1 and warn.criterion == CRITERION_TIME_TO_COLLISION
    assert warn.ttc_s == pytest.approx(2.8) and warn.in_path
    assert warn.closing_speed_mps == 8.0 and warn.closing_speed_std_mps == 0.3
    assert evaluate(obj(8.0 * 0.7, speed), speed).haptic_level == LEVEL_EBA


def test_each_level_needs_its_own_confidence():
    # 7 m ahead closing at 8 m/s: EBA at 2 sigma (7.4 m / 7.4 m/s = 1 s). With a
    # closing-speed sigma of 2.5 m/s the EBA bound (8 - 2 * 2.5 = 3 m/s) is far from it.
    sure = evaluate(obj(7.0, 8.0, closing_std=0.3), 8.0)
    unsure = evaluate(obj(7.0, 8.0, closing_std=2.5), 8.0)
    assert sure.haptic_level == LEVEL_EBA
    assert 1 <= unsure.haptic_level < LEVEL_EBA


def test_standing_queue_noise_gives_no_eba_and_nothing_above_level_1():
    # Ego stopped, car 4 m ahead, the tracker reads 1 m/s closing (noise) at 0.8 m/s std:
    # not significant at 1.5 sigma.
    assert evaluate(obj(4.0, 1.0, closing_std=0.8, gap_std=0.5), 0.0).danger < 7.0
    # 2.5 m ahead, 2 +- 0.3 m/s: significant, but a standing ego has nothing to brake.
    near = obj(2.5, 2.0, closing_std=0.3, gap_std=0.5)
    assert evaluate(near, 0.0).haptic_level == LEVEL_1
    # The same while the ego moves: at 1.5 sigma (gap 3.25 m, closing 1.55 m/s) braking at
    # 0.7 m/s^2 after a second avoids it (below time_min_deceleration_mps2): level 1; with
    # sharper estimates (2.8 m, 1.7 m/s: 1.3 m/s^2 needed) level 2.
    assert evaluate(near, 2.0).haptic_level == LEVEL_1
    sharp = obj(2.5, 2.0, closing_std=0.2, gap_std=0.2)
    assert evaluate(sharp, 2.0).haptic_level >= 2


def test_a_short_time_to_impact_that_gentle_braking_avoids_is_no_warning():
    # KITTI 0052: ego 2.2 m/s, lead 5 m ahead reading 1.9 m/s closing: TTC 2.6 s, but
    # braking after 1 s at 1.9^2 / (2 (5 - 1.9)) = 0.58 m/s^2 avoids it.
    lead = obj(5.0, 1.9, closing_std=0.2, gap_std=0.2)
    assert evaluate(lead, 2.2).danger < 7.0
    assert evaluate(lead, 2.2, config=DangerConfig(time_min_deceleration_mps2=0.0).validate()
                    ).haptic_level == LEVEL_1
    # Euro NCAP CCRm 30 km/h at TTC 2.1 s (5.8 m, 2.78 m/s): 1.26 m/s^2 needed: warned.
    assert evaluate(obj(5.84, 2.78, closing_std=0.1, gap_std=0.1), 8.33).haptic_level >= 1


def test_cyclist_passed_at_half_a_metre_is_a_level_1_warning_never_eba():
    # Ego 50 km/h, cyclist at 25 km/h, 0.91 + 0.4 + 0.5 m to the right of the centre.
    cyclist = obj(8.0, 6.95, lateral=-1.81, cls='Cyclist', lateral_std=0.3)
    result = evaluate(cyclist, 13.9)
    assert result.haptic_level == LEVEL_1 and not result.in_path
    assert result.lateral_clearance_m == pytest.approx(0.5)
    wide = evaluate(obj(8.0, 6.95, lateral=-2.91, cls='Cyclist', lateral_std=0.3), 13.9)
    assert wide.haptic_level == LEVEL_NONE          # 1.6 m: the 1.5 m rule is kept
    # A car at the same place is not a close-pass warning (not vulnerable), nor in path.
    assert evaluate(obj(8.0, 6.95, lateral=-2.3, lateral_std=0.3), 13.9).haptic_level == 0


def test_offset_car_overlapping_the_ego_is_in_path():
    # Half the car overlaps (y = 1.2 m, corridor 0.91 + 0.9): EBA when certain enough.
    result = evaluate(obj(6.0, 10.0, lateral=1.2, lateral_std=0.1), 10.0)
    assert result.in_path and result.haptic_level == LEVEL_EBA
    assert result.lateral_clearance_m == pytest.approx(1.2 - 1.81)
    # Known less well laterally (0.5 m): still a warning, not an emergency brake.
    vague = evaluate(obj(6.0, 10.0, lateral=1.2, lateral_std=0.5), 10.0)
    assert 1 <= vague.haptic_level < LEVEL_EBA


def test_track_width_beats_the_class_prior():
    narrow = evaluate(obj(6.0, 10.0, lateral=1.6, lateral_std=0.05, width_m=0.6), 10.0)
    prior = evaluate(obj(6.0, 10.0, lateral=1.6, lateral_std=0.05), 10.0)
    assert prior.in_path and not narrow.in_path


def test_crossing_pedestrian_predicted_in_path_at_arrival():
    # Ego 10 m/s, pedestrian 25 m ahead, 3 m right, walking left at 1.4 m/s: at the
    # arrival (2.5 s) it is at +0.5 m, in the path.
    walker = dict(lateral=-3.0, cls='Pedestrian', closing_std=0.2, lateral_std=0.15)
    result = evaluate(obj(25.0, 10.0, velocity_lateral_mps=1.4, velocity_lateral_std_mps=0.1,
                          **walker), 10.0)
    assert result.criterion == CRITERION_INTERSECTION and result.haptic_level >= LEVEL_1
    away = evaluate(obj(25.0, 10.0, velocity_lateral_mps=-1.4, velocity_lateral_std_mps=0.1,
                        **walker), 10.0)
    assert away.criterion == CRITERION_DISTANCE and away.haptic_level == LEVEL_NONE


def test_crossing_needs_a_measured_old_track_and_three_sigma():
    walker = dict(lateral=-3.0, cls='Pedestrian', closing_std=0.2, lateral_std=0.15,
                  velocity_lateral_mps=1.4)
    good = evaluate(obj(25.0, 10.0, velocity_lateral_std_mps=0.4, **walker), 10.0)
    drift = evaluate(obj(25.0, 10.0, velocity_lateral_std_mps=0.5, **walker), 10.0)  # 2.8 s
    young = evaluate(obj(25.0, 10.0, velocity_lateral_std_mps=0.1,
                         age_frames=CONFIG.crossing_min_track_age_frames - 1, **walker), 10.0)
    coasting = evaluate(obj(25.0, 10.0, velocity_lateral_std_mps=0.1, measured=False,
                            **walker), 10.0)
    assert good.haptic_level >= LEVEL_1
    assert [r.haptic_level for r in (drift, young, coasting)] == [0, 0, 0]


def test_braking_lead_is_warned_from_its_significant_deceleration():
    # Both at 50 km/h, lead 28 m ahead, closing at 2 m/s and rising at 5 +- 1 m/s^2.
    steady = evaluate(obj(28.0, 2.0), 13.9)
    braking = evaluate(obj(28.0, 2.0), 13.9, accel=(5.0, 1.0))
    noise = evaluate(obj(28.0, 2.0), 13.9, accel=(5.0, 6.0))     # not significant
    assert steady.haptic_level == LEVEL_NONE == noise.haptic_level
    assert braking.haptic_level >= LEVEL_1
    assert braking.time_to_impact_s < steady.time_to_impact_s
    assert braking.acceleration_longitudinal_mps2 == -5.0


def test_without_ego_speed_a_deceleration_never_raises_above_level_1():
    # KITTI 0052, camera only, before egomotion was valid: a lead 5 m ahead closing at
    # 2 m/s whose young track's onset fit read 10 m/s^2. Its speed (ego - closing) is
    # unknown, so how long it can keep braking is too: only level 1 may use it.
    assert evaluate(obj(5.0, 2.0), None, accel=(10.0, 1.0)).haptic_level <= LEVEL_1
    assert evaluate(obj(5.0, 2.0), None).haptic_level <= LEVEL_1
    # The same deceleration with the ego speed known escalates (the lead at 12 m/s).
    assert evaluate(obj(5.0, 2.0), 14.0, accel=(10.0, 1.0)).haptic_level > LEVEL_1


def test_without_ego_speed_relative_motion_still_decides():
    car = obj(8.0, 10.0)
    result = evaluate(car, None)
    assert result.haptic_level == LEVEL_EBA         # closing 10 m/s 8 m ahead
    evaluator = DangerEvaluator(CONFIG)
    frame = evaluator.evaluate(0.0, None, [car])
    assert not frame.ego_speed_valid and frame.haptic_level == LEVEL_EBA
    assert frame.skipped_criteria == list(SKIPPED_WITHOUT_EGO_SPEED)
    assert all(': ' in c for c in frame.skipped_criteria)
    assert DangerEvaluator(CONFIG).evaluate(0.0, 5.0, [car]).skipped_criteria == []


def test_parked_car_beside_the_path_gives_no_warning():
    for gap in (30.0, 15.0, 5.0, 1.0):
        result = evaluate(obj(gap, 13.9, lateral=-2.5), 13.9)
        assert result.haptic_level == LEVEL_NONE and not result.in_path
        assert result.danger <= CONFIG.proximity_max_danger


def test_tentative_behind_bumper_and_untrusted_tracks_are_not_evaluated():
    assert evaluate(obj(10.0, 10.0, confirmed=False), 10.0).criterion == CRITERION_NONE
    assert evaluate(obj(-0.5, 10.0), 10.0).zone == ZONE_IGNORED
    assert evaluate(obj(10.0, 10.0, range_trusted=False), 10.0).danger == 0.0


def test_tailgating_is_a_level_1_warning_only():
    speed = 13.9
    assert evaluate(obj(12.0, 0.0), speed).danger == 7.0             # 0.86 s gap
    assert evaluate(obj(2.0 * speed, 0.0), speed).haptic_level == LEVEL_NONE
    assert evaluate(obj(3.0, 0.0), 2.0).haptic_level == LEVEL_NONE   # queue: below 30 km/h
    assert evaluate(obj(12.0, 0.0), None).danger < 7.0               # no speed, no headway


def test_uncertain_velocity_gets_no_time_criterion():
    unsure = evaluate(obj(20.0, 10.0, closing_std=6.0), 10.0)      # a new track
    assert unsure.criterion == CRITERION_DISTANCE and unsure.haptic_level == LEVEL_NONE


class _Track:
    """A safedrive_msgs/Track-like object (the fields from_track reads)."""

    def __init__(self, covariance):
        self.id, self.class_name, self.state, self.age_frames = 4, 'Car', 1, 20
        self.longitudinal_m, self.lateral_m = 12.0, 0.5
        self.velocity_longitudinal_mps, self.velocity_lateral_mps = -3.0, 0.1
        self.position_std_m, self.longitudinal_std_m, self.lateral_std_m = 0.4, 0.0, 0.0
        self.velocity_longitudinal_std_mps, self.velocity_lateral_std_mps = 0.5, 0.2
        self.covariance, self.width_m = covariance, 0.0


def test_track_covariance_is_used_and_all_zero_means_unknown():
    unknown = from_track(_Track([0.0] * 16))
    assert unknown.longitudinal_std_m == 0.4 == unknown.lateral_std_m   # position_std_m
    assert math.isnan(unknown.width_m)
    cov = np.diag([0.25, 0.09, 0.36, 0.01])
    cov[1, 3] = cov[3, 1] = 0.02
    known = from_track(_Track(list(cov.ravel())))
    assert known.longitudinal_std_m == pytest.approx(0.5)
    assert known.lateral_std_m == pytest.approx(0.3)
    assert known.velocity_longitudinal_std_mps == pytest.approx(0.6)
    assert known.velocity_lateral_std_mps == pytest.approx(0.2)      # the larger std field
    assert known.lateral_velocity_covariance == pytest.approx(0.02)


def test_two_estimates_combine_by_precision_or_union():
    from safedrive_danger.fcw import combine
    assert combine((10.0, 0.5), (10.4, 0.2)) == (10.4, 0.2)       # agree: the sharper
    assert combine((10.0, 0.2), (10.4, 0.5)) == (10.0, 0.2)
    middle, sigma = combine((0.3, 0.5), (3.6, 0.8))               # 3.3 m apart: union
    assert middle == pytest.approx(1.95) and sigma == pytest.approx(1.65 + 0.8)
    assert combine((1.0, 0.1), (math.nan, math.inf)) == (1.0, 0.1)
    assert combine((0.0, 4.0), (64.0, 10.0), union=False) == (0.0, 4.0)   # a wild rate


def test_range_fit_gives_closing_speed_and_braking_with_honest_sigma():
    from safedrive_danger.history import RangeFit
    rng = np.random.default_rng(3)
    steady, braking = RangeFit(1.5), RangeFit(1.5)
    for i in range(16):
        t = 0.1 * i
        noise = rng.normal(0.0, 0.5, 2)
        a = steady.update(t, {1: (30.0 - 8.0 * t + noise[0], 0.5, 0.0, 0.3)})[1]
        b = braking.update(t, {1: (30.0 - 3.0 * t * t + noise[1], 0.5, 0.0, 0.3)})[1]
    assert a.closing_mps == pytest.approx(8.0, abs=3 * a.closing_std_mps)
    assert 0.2 < a.closing_std_mps < 0.5             # 0.5 m over 1.5 s: about 0.3 m/s
    assert a.accel_std_mps2 > 1.0                     # a quadratic term is not visible
    assert b.accel_mps2 == pytest.approx(6.0, abs=3 * b.accel_std_mps2)
    assert b.closing_mps == pytest.approx(6.0 * 1.5, abs=3 * b.closing_std_mps)
    assert a.lateral_m == pytest.approx(0.0, abs=0.3) and a.lateral_std_m < 0.3


def test_onset_fit_finds_a_braking_lead_and_not_a_steady_one():
    from safedrive_danger.history import RangeFit

    def run(seed, brake_at_s, bias_m):
        # 40 m at 14 m/s closing 0, white 1.4 m + a per-object bias; reported sigma 2.5 m.
        fit = RangeFit(1.5, onset_window_s=3.0, onset_sigma=3.5, min_noise_share=0.5)
        rng = np.random.default_rng(seed)
        found = []
        for i in range(50):
            t = 0.1 * i
            after = max(t - brake_at_s, 0.0)
            x = 40.0 - 0.5 * 6.0 * after * after + bias_m + rng.normal(0.0, 1.4)
            result = fit.update(t, {1: (x, 2.5, 0.0, 0.3)})[1]
            found.append(result is not None and math.isfinite(result.onset_s))
        return found, result

    delays = []
    for seed in range(10):
        steady, _ = run(seed, math.inf, bias_m=-3.0)
        assert not any(steady), seed           # the search alone finds no onset
        braking, last = run(seed, 2.0, bias_m=-3.0)
        delays.append(0.1 * braking.index(True) - 2.0)
        # The best-case SNR (targets.braking_snr, onset known, true 1.4 m sigma) reaches
        # 3.5 about 1.05 s after the onset; the fit knows no onset and assumes at least
        # sqrt(0.5) x 2.5 = 1.77 m (range_fit_min_noise_share): about 1.3-1.7 s.
        assert 0.0 < delays[-1] <= 2.2, seed
        # ... with the lead's deceleration and its closing speed now (6 m/s^2 x 2.9 s).
        assert last.onset_accel_mps2 == pytest.approx(6.0, abs=3.0 * last.onset_accel_std_mps2)
        assert last.onset_closing_mps == pytest.approx(6.0 * 2.9,
                                                       abs=3.0 * last.onset_closing_std_mps)
    assert np.mean(delays) < 1.8


def test_crossing_needs_a_lateral_speed_in_consecutive_frames():
    walker = obj(25.0, 10.0, lateral=-3.0, cls='Pedestrian', closing_std=0.2, lateral_std=0.15,
                 velocity_lateral_mps=1.4, velocity_lateral_std_mps=0.1)
    evaluator = DangerEvaluator(CONFIG)
    criteria = [evaluator.evaluate(0.1 * i, 10.0, [walker]).objects[0].criterion
                for i in range(CONFIG.crossing_persistence_frames)]
    assert criteria[:-1] == [CRITERION_DISTANCE] * (CONFIG.crossing_persistence_frames - 1)
    assert criteria[-1] == CRITERION_INTERSECTION


def test_a_bump_in_a_queue_is_level_1_at_most():
    # Ego creeping at 0.8 m/s, car 1 m ahead standing: impact at 0.8 m/s (< 1 m/s).
    bump = evaluate(obj(1.0, 0.8, closing_std=0.1, gap_std=0.1), 0.8)
    assert bump.haptic_level == LEVEL_1
    # At 2 m/s the same gap is a real warning.
    assert evaluate(obj(1.0, 2.0, closing_std=0.1, gap_std=0.1), 2.0).haptic_level >= 2


def _onset_loop(fit, history, stamp_s):
    """The onset search as first written (one fit per onset in a Python loop): the
    reference the vectorised RangeFit._onset must agree with."""
    from safedrive_danger.history import _weighted_fit
    if len(history) < 2 * fit.min_points:
        return None
    t, x, sigma = (np.array(v, float) for v in list(zip(*history))[:3])
    t = t - stamp_s
    line = _weighted_fit(t, x, sigma, 2)
    if line is None:
        return None
    residual = x - np.polyval(line[0][::-1], t)
    keep = np.abs(residual) <= fit.outlier_sigma * sigma * fit._noise_scale(residual, sigma, 2)
    t, x, sigma = t[keep], x[keep], sigma[keep]
    best = None
    for t0 in t[(t <= -fit.onset_min_after_s + 1e-6) & (t > t.min() + 0.3)]:
        after = np.maximum(t - t0, 0.0)
        design = np.column_stack([np.ones_like(t), t, -0.5 * after ** 2]) / sigma[:, None]
        normal = design.T @ design
        if np.linalg.cond(normal) > 1e12:
            continue
        cov = np.linalg.inv(normal)
        coef = cov @ design.T @ (x / sigma)
        model = np.column_stack([np.ones_like(t), t, -0.5 * after ** 2]) @ coef
        cov = cov * fit._noise_scale(x - model, sigma, 3) ** 2
        z = coef[2] / math.sqrt(cov[2, 2])
        if best is None or z > best[0]:
            best = (z, t0, coef, cov)
    if best is None or best[0] < fit.onset_sigma:
        return None
    _, t0, coef, cov = best
    grad = np.array([0.0, -1.0, -t0])
    closing = (float(-(coef[1] + coef[2] * t0)), float(math.sqrt(grad @ cov @ grad)))
    return float(t0), float(coef[2]), float(math.sqrt(cov[2, 2])), closing


def test_vectorised_onset_search_agrees_with_the_loop():
    # Steady and braking leads, heavy-tailed noise, missed frames: same onset, same numbers.
    from safedrive_danger.history import RangeFit
    fit = RangeFit(1.5, onset_window_s=3.0, onset_sigma=3.5, min_noise_share=0.5)
    rng = np.random.default_rng(7)
    found = 0
    for case in range(60):
        brake_at = rng.uniform(0.5, 3.0) if case % 2 else math.inf
        decel, white = rng.uniform(2.0, 8.0), rng.uniform(0.2, 2.0)
        history = []
        for i in range(31):
            t = 0.1 * i
            if rng.random() < 0.05:
                continue
            after = max(t - brake_at, 0.0)
            noise = white * (6.0 if rng.random() < 0.03 else 1.0) * rng.normal()
            history.append((t, 40.0 - 0.5 * decel * after ** 2 + noise, 1.5 * white))
        expected, got = _onset_loop(fit, history, 3.0), fit._onset(history, 3.0)
        assert (expected is None) == (got is None), case
        if expected is not None:
            found += 1
            assert got[0] == expected[0]
            assert np.allclose(got[1:3], expected[1:3], rtol=1e-9, atol=1e-9)
            assert np.allclose(got[3], expected[3], rtol=1e-9, atol=1e-9)
    assert found >= 10


def test_an_onset_search_with_every_point_off_the_line_finds_no_onset():
    # Ranges from two objects in turns (0 and 40 m, sigma 0.1 m): the straight line runs
    # between them, so no point is within outlier_sigma of it. That is "no onset", not an
    # exception (which made the danger node call the frame invalid).
    from safedrive_danger.history import RangeFit
    fit = RangeFit(1.5, onset_window_s=3.0, onset_sigma=3.5, min_noise_share=0.5)
    history = [(0.1 * i, 40.0 * (i % 2), 0.1) for i in range(30)]
    assert fit._line_inliers(history, 3.0)[1].size == 0
    assert fit._onset(history, 3.0) is None


def test_a_heavy_tail_error_at_the_newest_point_enters_no_fit():
    from safedrive_danger.history import RangeFit
    rng = np.random.default_rng(5)
    fit = RangeFit(1.5)
    for i in range(20):
        t = 0.1 * i
        result = fit.update(t, {1: (20.0 - 5.0 * t + rng.normal(0.0, 0.3), 0.3,
                                    -2.2 + rng.normal(0.0, 0.2), 0.2)})[1]
    # A size-cue range 8 m short and a lateral error of 2.5 m (into the path): predicted
    # off by more than 3 sigma by the track's own fit, so the fit does not follow them.
    result = fit.update(2.0, {1: (10.0 - 8.0, 0.3, 0.3, 0.2)})[1]
    assert result.gap_m == pytest.approx(10.0, abs=1.0)
    assert result.closing_mps == pytest.approx(5.0, abs=1.5)
    assert result.lateral_m == pytest.approx(-2.2, abs=0.3)
    # Three in a row on the same side: another object (a track taking over another one).
    for i in range(1, 9):
        result = fit.update(2.0 + 0.1 * i, {1: (30.0, 0.3, -2.2, 0.2)})[1]
    assert result.gap_m == pytest.approx(30.0, abs=0.5)


def test_a_coasting_track_is_not_moved_by_an_insignificant_lateral_slope():
    from safedrive_danger.history import RangeFit
    fit = RangeFit(1.5)
    lateral = [-2.3, -2.1, -2.3, -2.0, -2.2, -1.9, -2.1, -1.8, -2.0, -1.9]   # 0.4 m drift
    for i, y in enumerate(lateral):
        result = fit.update(0.1 * i, {1: (10.0, 0.5, y, 0.5)})[1]
    slope = result.lateral_speed_mps
    assert abs(slope) < 2.0 * result.lateral_speed_std_mps       # not significant
    newest = result.lateral_m
    for i in range(1, 4):                                           # coasting: no samples
        result = fit.update(0.9 + 0.1 * i, {1: None})[1]
    assert result.lateral_m == pytest.approx(newest)


def test_a_braking_onset_needs_a_lead_that_does_not_reverse():
    from safedrive_danger.fcw import braking_onset
    from safedrive_danger.history import RangeFitResult
    fit = RangeFitResult(2.0, 0.6, 2.0, 0.5, 0.0, 1.0, 0.0, 0.2, 0.0, 0.3, onset_s=-0.8,
                         onset_accel_mps2=12.0, onset_accel_std_mps2=2.7,
                         onset_closing_mps=9.1, onset_closing_std_mps=2.0)
    assert not braking_onset(fit, 1.39)       # creeping ego: the lead would back at 28 km/h
    assert braking_onset(fit, 8.0)            # 9.1 - 2 x 2.0 <= 8: a lead braking to a stop
    assert braking_onset(fit, None)           # no ego speed: no test
    assert not braking_onset(RangeFitResult(*[1.0] * 10), 8.0)      # no onset found


def test_the_range_fit_can_make_a_closing_speed_known():
    # The tracker's velocity sigma above max_velocity_std_mps (one outlier inflated it);
    # the track's own ranges give 20 +- 2 m/s: the time criterion is evaluated.
    from safedrive_danger.history import RangeFitResult
    lead = obj(40.0, 20.0, closing_std=6.0, gap_std=2.0)
    fit = RangeFitResult(40.0, 2.0, 20.0, 2.0, 0.0, 5.0, 0.0, 0.1, 0.0, 0.1)
    assert evaluate_object(lead, 20.0, KNOWN, CONFIG).criterion == CRITERION_DISTANCE
    assert evaluate_object(lead, 20.0, KNOWN, CONFIG, fit).haptic_level >= LEVEL_1


def test_a_steady_approach_is_measured_over_the_whole_onset_window():
    # CCRs 10 km/h inside the camera's near limit: 0.9 m per frame. The 1.5 s fit gives
    # the closing speed to about 0.54 m/s, the 3 s line to about 0.19 m/s.
    from safedrive_danger.history import RangeFit
    rng = np.random.default_rng(11)
    fit = RangeFit(1.5, onset_window_s=3.0, onset_sigma=3.5, min_noise_share=0.5)
    for i in range(31):
        t = 0.1 * i
        result = fit.update(t, {1: (10.0 - 2.78 * t + rng.normal(0.0, 0.9), 0.93, 0.0,
                                    0.3)})[1]
    (gap, gap_std), (closing, closing_std) = result.steady
    assert closing_std < 0.5 * result.closing_std_mps
    assert closing == pytest.approx(2.78, abs=3.0 * closing_std)
    assert gap == pytest.approx(10.0 - 2.78 * 3.0, abs=3.0 * gap_std)
    assert result.onset_z < 3.5 and math.isnan(result.onset_s)


def test_track_age_and_crossing_persistence_are_tested_side_by_side():
    # A new track of a crossing cyclist, significant from its 5th frame: the crossing
    # counts at the age limit (10 frames), not 3 frames after it.
    evaluator = DangerEvaluator(CONFIG)
    criteria = []
    for age in range(5, 13):
        cyclist = obj(12.0, 8.33, lateral=-6.0, cls='Cyclist', closing_std=0.3,
                      lateral_std=0.2, velocity_lateral_mps=4.2, velocity_lateral_std_mps=0.5,
                      age_frames=age)
        criteria.append(evaluator.evaluate(0.1 * age, 8.33, [cyclist]).objects[0].criterion)
    first = 5 + criteria.index(CRITERION_INTERSECTION)
    assert first == CONFIG.crossing_min_track_age_frames


def test_a_track_behind_the_bumper_that_its_measurement_puts_ahead_is_not_ignored():
    from safedrive_danger.levels import ZONE_IGNORED
    overshot = obj(-0.2, 2.8, measured_longitudinal_m=0.5, measured_longitudinal_std_m=0.9)
    assert evaluate(overshot, 2.8).zone != ZONE_IGNORED
    behind = obj(-0.2, 2.8, measured_longitudinal_m=-0.1, measured_longitudinal_std_m=0.9)
    assert evaluate(behind, 2.8).zone == ZONE_IGNORED
    coasting = obj(-0.2, 2.8, measured=False, measured_longitudinal_m=0.5,
                   measured_longitudinal_std_m=0.9)
    assert evaluate(coasting, 2.8).zone == ZONE_IGNORED
