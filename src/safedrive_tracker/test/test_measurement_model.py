# SPDX-License-Identifier: Apache-2.0
"""Measurement noise from ranging's sigmas: line-of-sight correlation, and when it applies."""
import math

import numpy as np
import pytest

from safedrive_common.scenarios import Measurement
from safedrive_tracker.core import (
    LATERAL_RESIDUAL_STD_M, make_tracker, measurement_noise, STATE_TENTATIVE, TrackerConfig)

CAMERA_XY = (-1.65, 0.0)


def _at(x, y, sx, sy):
    return Measurement('Cyclist', x, y, longitudinal_std_m=sx, lateral_std_m=sy)


def test_ranging_sigmas_are_correlated_along_the_line_of_sight():
    # Ranging builds sigma_y as hypot(tan(bearing) sigma_x, box and face terms).
    x, y, sx = 25.0, -12.0, 2.0
    tan = (y - CAMERA_XY[1]) / (x - CAMERA_XY[0])
    sy = math.hypot(tan * sx, 0.2)
    std, cov = measurement_noise(TrackerConfig(), [_at(x, y, sx, sy)], CAMERA_XY)
    assert std[0] == pytest.approx([sx, sy])
    assert cov[0] == pytest.approx(sx * sx * tan)


def test_lateral_sigma_too_small_for_a_depth_error_is_taken_as_independent():
    # 0.7 m lateral beside 2 m of range at a 24 deg bearing: not a line-of-sight error.
    std, cov = measurement_noise(TrackerConfig(), [_at(25.0, -12.0, 2.0, 0.7)], CAMERA_XY)
    assert std[0] == pytest.approx([2.0, 0.7])
    assert cov[0] == 0.0
    # Straight ahead the depth part vanishes: correlated as before (tiny covariance).
    std, cov = measurement_noise(TrackerConfig(), [_at(25.0, 0.1, 2.0, 0.7)], CAMERA_XY)
    assert std[0] == pytest.approx([2.0, 0.7])
    assert 0.0 < cov[0] < 0.05
    assert LATERAL_RESIDUAL_STD_M > 0.0


def test_crossing_cyclist_with_independent_noise_keeps_one_track():
    """A cyclist crossing at 4.2 m/s, 30 -> 5 m ahead at a 27 deg bearing, ego 8.3 m/s;
    range noise 2 m and lateral noise 0.7 m drawn apart, both reported. With the lateral
    sigma raised to the depth part (0.05 m left across the line of sight) the track
    split in most runs."""
    times = np.arange(0.0, 3.0, 0.1)
    split_runs = 0
    for seed in range(10):
        rng = np.random.default_rng(seed)
        tracker = make_tracker(TrackerConfig())
        ids = set()
        for t in times:
            x, y = 30.0 - 8.33 * t, -15.0 + 4.17 * t
            m = _at(x + rng.normal(0.0, 2.0 * x / 30.0), y + rng.normal(0.0, 0.7),
                    2.0 * x / 30.0, 0.7)
            for track in tracker.update(t, [m], ego_speed_mps=8.33):
                if track.state != STATE_TENTATIVE and track.missed_frames == 0:
                    ids.add(track.id)
        split_runs += len(ids) > 1
    assert split_runs <= 1
