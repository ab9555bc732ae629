# SPDX-License-Identifier: Apache-2.0
"""Per-frame horizon estimation on a synthetic scene whose camera pitch is known."""
import numpy as np
import pytest

from safedrive_ranging.camera_model import CameraModel, CameraMount
from safedrive_ranging.pitch import HorizonEstimator, PITCH_CALIBRATED, PITCH_ESTIMATED
from safedrive_ranging.priors import CLASS_PRIORS
from safedrive_ranging.ranging import RangingConfig

P = np.array([[721.5, 0.0, 609.6, 0.0], [0.0, 721.5, 172.9, 0.0], [0.0, 0.0, 1.0, 0.0]])
SIZE = (1242, 375)
TRUE_PITCH = 0.012   # rad, the camera looks down by 0.7 degrees more than calibrated


def scene_boxes(camera, rng, count=6):
    """Boxes of cars (heights drawn from the class spread) at 12-48 m, and their truth."""
    car = CLASS_PRIORS['Car']
    xs = rng.uniform(12.0, 48.0, count)
    ys = rng.uniform(-6.0, 6.0, count)
    boxes = []
    for x, y in zip(xs, ys):
        height = car.height_m + rng.normal(0.0, car.height_std_m)
        corners = np.array([[x, y + s * 0.8, z] for s in (-1, 1) for z in (0.0, height)])
        pixels = camera.project_vehicle(corners)
        boxes.append([*pixels.min(axis=0), *pixels.max(axis=0)])
    return np.array(boxes), xs


def test_pitch_is_recovered_and_makes_far_objects_better():
    rng = np.random.default_rng(7)
    truth_camera = CameraModel(P, CameraMount(pitch_rad=TRUE_PITCH), SIZE)
    calibrated = CameraModel(P, CameraMount(pitch_rad=0.0), SIZE)
    config = RangingConfig()
    estimated = HorizonEstimator(config, correlation_s=1.0)
    fixed = HorizonEstimator(config, enabled=False)
    errors_est, errors_fixed, pitches, sources = [], [], [], []
    for frame in range(40):
        boxes, xs = scene_boxes(truth_camera, rng)
        names = ['Car'] * len(boxes)
        result, pitch = estimated.range_frame(calibrated, boxes, names, stamp_s=0.1 * frame)
        base, base_pitch = fixed.range_frame(calibrated, boxes, names)
        assert base_pitch.source == PITCH_CALIBRATED
        pitches.append(pitch.pitch_rad)
        sources.append(pitch.source)
        if frame >= 10:
            errors_est += list(result.longitudinal_m - xs)
            errors_fixed += list(base.longitudinal_m - xs)
    assert np.mean(pitches[10:]) == pytest.approx(TRUE_PITCH, abs=0.002)
    assert sources[-1] == PITCH_ESTIMATED
    rmse_est = np.sqrt(np.mean(np.square(errors_est)))
    rmse_fixed = np.sqrt(np.mean(np.square(errors_fixed)))
    assert rmse_est < 0.85 * rmse_fixed, (rmse_est, rmse_fixed)


def test_without_objects_the_pitch_returns_to_the_calibration():
    camera = CameraModel(P, CameraMount(pitch_rad=0.0), SIZE)
    estimator = HorizonEstimator(RangingConfig(), correlation_s=0.5)
    estimator.offset_px, estimator.variance_px2, estimator.last_stamp_s = 8.0, 1.0, 0.0
    _, pitch = estimator.range_frame(camera, np.zeros((0, 4)), [], stamp_s=5.0)
    assert pitch.source == PITCH_CALIBRATED
    assert abs(pitch.pitch_rad) < 1e-4
