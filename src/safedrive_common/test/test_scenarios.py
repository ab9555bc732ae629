# SPDX-License-Identifier: Apache-2.0
"""The scenario generator: kinematics, collisions, occlusion and the measurement model."""
import math

import numpy as np
import pytest

from safedrive_common import scenarios
from safedrive_common.scenarios import (
    Actor, Axis, measure, measure_frame, NoiseModel, simulate, TRACKER_SCENARIOS)


def test_axis_constant_acceleration_matches_closed_form():
    axis = Axis(10.0, 5.0, accelerations=((1.0, 2.0),))
    x, v = axis.sample([0.0, 1.0, 3.0])
    # 0-1 s at 5 m/s, then 2 s at +2 m/s^2: 15 + 5*2 + 0.5*2*4 = 29 m, 9 m/s.
    np.testing.assert_allclose(x, [10.0, 15.0, 29.0])
    np.testing.assert_allclose(v, [5.0, 5.0, 9.0])


def test_braking_stops_and_does_not_reverse():
    axis = Axis(0.0, 10.0, accelerations=((0.0, -5.0),))
    x, v = axis.sample([1.0, 2.0, 5.0])
    np.testing.assert_allclose(v, [5.0, 0.0, 0.0])
    np.testing.assert_allclose(x, [7.5, 10.0, 10.0])   # v^2 / (2a) = 10 m


def test_lateral_axis_may_cross_zero():
    axis = Axis(1.0, -1.0, stop_at_zero=False)
    x, _ = axis.sample([3.0])
    assert x[0] == pytest.approx(-2.0)


def test_simulate_gives_relative_truth_at_10_hz():
    lead = Actor(7, 'Car', x=Axis(20.0, 10.0), y=1.5)
    scenario = simulate('s', [lead], Axis(0.0, 15.0), duration_s=2.0)
    assert len(scenario.frames) == 21
    assert np.diff([f.t_s for f in scenario.frames]) == pytest.approx(0.1)
    last = scenario.frames[-1]
    assert last.ego_speed_mps == pytest.approx(15.0)
    (truth,) = last.objects
    assert truth.track_id == 7 and truth.class_name == 'Car'
    assert truth.longitudinal_m == pytest.approx(20.0 - 5.0 * 2.0)
    assert truth.lateral_m == pytest.approx(1.5)
    assert truth.velocity_longitudinal_mps == pytest.approx(-5.0)
    assert not scenario.collision


def test_collision_found_and_frames_end_there():
    # Stationary car 20 m ahead, ego at 10 m/s: impact after 2 s.
    target = Actor(1, 'Car', x=Axis(20.0), y=0.5)
    scenario = simulate('ccrs', [target], Axis(0.0, 10.0), duration_s=5.0)
    assert scenario.collision
    assert scenario.events['impact_s'] == pytest.approx(2.0, abs=0.002)
    assert scenario.frames[-1].t_s <= scenario.events['impact_s'] + 1e-9
    assert scenario.frames[-1].objects[0].longitudinal_m == pytest.approx(0.0, abs=0.05)


def test_no_collision_when_lateral_offset_clears_the_car():
    parked = Actor(1, 'Car', x=20.0, y=2.5)   # 2.5 m > 0.9 + 0.9 m; numbers: fixed
    scenario = simulate('pass', [parked], Axis(0.0, 10.0), duration_s=5.0)
    assert not scenario.collision
    assert len(scenario.frames) == 51


def test_hidden_interval_marks_exactly_those_frames_invisible():
    scenario = TRACKER_SCENARIOS['occluded_car']()
    hidden = [f.t_s for f in scenario.frames if not f.objects[0].visible]
    assert hidden == pytest.approx([2.5, 2.6, 2.7, 2.8, 2.9])


def test_measure_skips_hidden_objects():
    scenario = TRACKER_SCENARIOS['occluded_car']()
    noise = NoiseModel(miss_probability=0.0)
    per_frame = measure(scenario, noise, np.random.default_rng(1))
    counts = [len(m) for m in per_frame]
    assert counts == [0 if not f.objects[0].visible else 1 for f in scenario.frames]
    assert per_frame[0][0].truth_id == 1


@pytest.mark.parametrize('distance_m, relative_std', [(10.0, 0.01), (50.0, 0.05)])
def test_longitudinal_noise_grows_with_distance(distance_m, relative_std):
    noise = NoiseModel(miss_probability=0.0)
    frame = scenarios.Frame(0.0, 0.0, [scenarios.ObjectTruth(1, 'Car', distance_m, 0.0,
                                                             0.0, 0.0)])
    rng = np.random.default_rng(2)
    errors = [measure_frame(frame, noise, rng)[0].longitudinal_m - distance_m
              for _ in range(4000)]
    assert np.std(errors) / distance_m == pytest.approx(relative_std, rel=0.08)
    assert abs(np.mean(errors)) < 0.1 * relative_std * distance_m


def test_lateral_noise_between_near_and_far_values():
    noise = NoiseModel()
    assert noise.lateral_std_m(5.0) == pytest.approx(0.1)
    assert noise.lateral_std_m(30.0) == pytest.approx(0.15)
    assert noise.lateral_std_m(80.0) == pytest.approx(0.2)


def test_miss_probability_is_respected():
    noise = NoiseModel(miss_probability=0.3)
    frame = scenarios.Frame(0.0, 0.0, [scenarios.ObjectTruth(1, 'Car', 20.0, 0.0, 0.0, 0.0)])
    rng = np.random.default_rng(3)
    detected = np.mean([len(measure_frame(frame, noise, rng)) for _ in range(4000)])
    assert detected == pytest.approx(0.7, abs=0.03)


def test_out_of_view_objects_are_not_measured():
    noise = NoiseModel(miss_probability=0.0)
    objects = [scenarios.ObjectTruth(1, 'Car', -3.0, 0.0, 0.0, 0.0),     # behind the bumper
               scenarios.ObjectTruth(2, 'Car', 5.0, 8.0, 0.0, 0.0),      # 58 deg off axis
               scenarios.ObjectTruth(3, 'Car', 90.0, 0.0, 0.0, 0.0),     # too far
               scenarios.ObjectTruth(4, 'Car', 30.0, 3.0, 0.0, 0.0)]
    measured = measure_frame(scenarios.Frame(0.0, 0.0, objects), noise,
                             np.random.default_rng(4))
    assert [m.truth_id for m in measured] == [4]


def test_cut_off_bottom_reports_an_upper_bound():
    noise = NoiseModel(miss_probability=0.0, cut_off_m=5.9)
    frame = scenarios.Frame(0.0, 0.0, [scenarios.ObjectTruth(1, 'Car', 3.0, 0.0, 0.0, 0.0)])
    (measured,) = measure_frame(frame, noise, np.random.default_rng(5))
    assert measured.status == scenarios.STATUS_CUT_OFF_BOTTOM
    assert measured.longitudinal_m == pytest.approx(5.9)


def test_status_values_match_the_message():
    from safedrive_msgs.msg import RangedObject
    assert scenarios.STATUS_OK == RangedObject.STATUS_OK
    assert scenarios.STATUS_ABOVE_HORIZON == RangedObject.STATUS_ABOVE_HORIZON
    assert scenarios.STATUS_CUT_OFF_BOTTOM == RangedObject.STATUS_CUT_OFF_BOTTOM
    assert scenarios.STATUS_BEYOND_MAX_RANGE == RangedObject.STATUS_BEYOND_MAX_RANGE
    assert scenarios.STATUS_INVALID_BOX == RangedObject.STATUS_INVALID_BOX
    assert scenarios.STATUS_TRUNCATED_SIDE == RangedObject.STATUS_TRUNCATED_SIDE


@pytest.mark.parametrize('name', sorted(TRACKER_SCENARIOS))
def test_tracker_scenarios_are_collision_free_and_in_view(name):
    scenario = TRACKER_SCENARIOS[name]()
    assert not scenario.collision
    assert len(scenario.frames) >= 60
    noise = NoiseModel()
    for frame in scenario.frames:
        assert all(noise.in_view(o) for o in frame.objects)


def test_pedestrians_really_cross_each_other():
    scenario = TRACKER_SCENARIOS['pedestrians_crossing']()
    first, last = scenario.frames[0].objects, scenario.frames[-1].objects
    assert first[0].lateral_m > first[1].lateral_m
    assert last[0].lateral_m < last[1].lateral_m
    crossing = min(scenario.frames, key=lambda f: abs(f.objects[0].lateral_m))
    assert crossing.t_s == pytest.approx(scenario.events['crossing_s'], abs=0.06)


def test_label_box_model_reproduces_both_figures_of_every_band():
    errors = scenarios.MEASURED_LABEL_BOX_ERRORS
    noise = NoiseModel.label_boxes()
    assert 'safedrive-eval-ranging' in noise.source
    edges = errors.edges_m
    for i, (rmse, share) in enumerate(zip(errors.longitudinal_rmse_m,
                                          errors.share_over_threshold)):
        middle = 0.5 * (edges[i] + edges[i + 1])
        model_rmse, model_share = noise.band_figures(middle)
        assert model_rmse == pytest.approx(rmse, rel=1e-6)
        assert model_share == pytest.approx(share, abs=0.005)
        assert noise.lateral_std_m(middle) == errors.lateral_rmse_m[i]
    # 10-20 m has fewer errors beyond 2 m than a Gaussian of its RMSE: a heavy tail.
    assert noise.tail_share(15.0) > 0.02
    # Beyond the table the sigma grows with d^2 from the last band's middle (45 m).
    assert noise.longitudinal_std_m(90.0) == pytest.approx(4.0 * 4.81)


def test_measured_model_reproduces_the_held_out_figures_of_every_band():
    errors = scenarios.MEASURED_RANGING_ERRORS
    noise = NoiseModel.measured(miss_probability=0.0)
    assert '--kitti-tracking' in noise.source and noise.object_bias_share > 0.5
    for i in range(5):
        middle = 5.0 + 10.0 * i
        frame = scenarios.Frame(0.0, 0.0, [scenarios.ObjectTruth(1, 'Car', middle, 0.0, 0.0,
                                                                 0.0)])
        rng = np.random.default_rng(i)
        # A new object per draw (fresh per-object errors), as over many objects.
        measured = [measure_frame(frame, noise, rng, {})[0] for _ in range(20000)]
        errors_m = np.array([m.longitudinal_m - middle for m in measured])
        lateral = np.array([m.lateral_m for m in measured])
        assert np.mean(errors_m) == pytest.approx(errors.longitudinal_bias_m[i], abs=0.08)
        # (0-10 m: ranges clipped at 0 cut the far tail's negative side)
        assert np.sqrt(np.mean(errors_m ** 2)) == pytest.approx(
            errors.longitudinal_rms_m[i], rel=0.1 if i == 0 else 0.06)
        robust = 1.4826 * np.median(np.abs(errors_m - np.median(errors_m)))
        assert robust == pytest.approx(errors.longitudinal_robust_sigma_m[i], rel=0.06)
        assert np.sqrt(np.mean(lateral ** 2)) == pytest.approx(errors.lateral_rms_m[i],
                                                               rel=0.1)
        # Ranging reports the robust sigma (66-75 % within 1 sigma beyond 10 m).
        assert measured[0].longitudinal_std_m == pytest.approx(
            errors.longitudinal_robust_sigma_m[i])
        assert measured[0].lateral_std_m == pytest.approx(errors.lateral_robust_sigma_m[i])
    assert noise.object_lateral_std_m(25.0, 6.0) == pytest.approx(0.70)


def test_per_object_error_is_constant_over_a_run():
    noise = NoiseModel.measured(miss_probability=0.0)
    car = Actor(1, 'Car', x=Axis(25.0), y=0.0)
    scenario = simulate('parked', [car], Axis(0.0), duration_s=20.0)
    # Per object: a relative range error (sqrt(0.7) * 1.77 m / 25 m: the smallest sigma /
    # range beyond 10 m) and a lateral offset (sqrt(0.7) * 0.15 m); the rest is white.
    own = noise.longitudinal_object_std_m(25.0)
    assert own == pytest.approx(math.sqrt(0.7) * 1.77)
    assert noise.longitudinal_white_std_m(25.0) == pytest.approx(math.sqrt(1.77 ** 2 - own ** 2))
    means = []
    for seed in range(40):
        ranges = np.array([f[0].longitudinal_m for f in measure(
            scenario, noise, np.random.default_rng(seed))]) - 25.0
        means.append(np.mean(ranges) - noise.bias_m(25.0))
        # Within a run the scatter is the white part only (plus tails) ...
        white = 1.4826 * np.median(np.abs(ranges - np.median(ranges)))
        assert white == pytest.approx(noise.longitudinal_white_std_m(25.0), rel=0.25)
    # ... and the run's mean error varies from seed to seed by the per-object part.
    assert np.std(means) == pytest.approx(own, rel=0.3)


def test_heavy_tail_fit_falls_back_to_a_gaussian():
    # A Gaussian of the RMSE already has too few errors beyond the threshold: no tail.
    sigma, share = scenarios.fit_heavy_tail(1.0, 0.2)
    assert (sigma, share) == (1.0, 0.0)


def test_measured_near_limit_gives_cut_off_status_with_a_size_cue_distance():
    noise = NoiseModel.measured(miss_probability=0.0)
    assert noise.cut_off_m == scenarios.KITTI_NEAR_LIMIT_M
    frame = scenarios.Frame(0.0, 0.0, [scenarios.ObjectTruth(1, 'Car', 3.0, 0.0, 0.0, 0.0)])
    rng = np.random.default_rng(7)
    values = [measure_frame(frame, noise, rng)[0] for _ in range(200)]
    assert all(m.status == scenarios.STATUS_CUT_OFF_BOTTOM for m in values)
    assert np.std([m.longitudinal_m for m in values]) > 0.3     # a noisy estimate, no bound
