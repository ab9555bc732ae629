# SPDX-License-Identifier: Apache-2.0
"""Measurement noise from ranging's sigmas: line-of-sight correlation and its floor."""
import math

import numpy as np
import pytest

from safedrive_common.scenarios import Measurement
from safedrive_tracker.core import measurement_noise, ranging_floor_std_m, TrackerConfig

CAMERA_XY = (-1.65, 0.0)


def _at(x, y, sx, sy, cls='Cyclist'):
    return Measurement(cls, x, y, longitudinal_std_m=sx, lateral_std_m=sy)


def _across_line_of_sight_std(x, y, std, cov):
    """1-sigma of the measurement noise across the line of sight from the camera."""
    r = np.array([x - CAMERA_XY[0], y - CAMERA_XY[1]])
    across = np.array([-r[1], r[0]]) / np.hypot(*r)
    R = np.array([[std[0] ** 2, cov], [cov, std[1] ** 2]])
    return math.sqrt(across @ R @ across)


def test_ranging_sigmas_are_correlated_along_the_line_of_sight():
    # Ranging builds sigma_y as hypot(tan(bearing) sigma_x, box, face and floor terms).
    x, y, sx = 25.0, -12.0, 2.0
    tan = (y - CAMERA_XY[1]) / (x - CAMERA_XY[0])
    sy = math.hypot(tan * sx, 0.3)
    std, cov = measurement_noise(TrackerConfig(), [_at(x, y, sx, sy)], CAMERA_XY)
    assert std[0] == pytest.approx([sx, sy])
    assert cov[0] == pytest.approx(sx * sx * tan)
    assert _across_line_of_sight_std(x, y, std[0], cov[0]) == pytest.approx(
        0.3 * math.cos(math.atan(tan)), rel=0.05)


@pytest.mark.parametrize('cls', ['Cyclist', 'Car'])
def test_short_lateral_sigma_keeps_ranging_floor_across_the_line_of_sight(cls):
    # 0.7 m lateral beside 2 m of range at a 24 deg bearing: less than the depth part.
    # The lateral sigma is raised to it, and across the line of sight the error keeps at
    # least ranging's own floor (it was 0.05 m: over-confident).
    x, y = 25.0, -12.0
    std, cov = measurement_noise(TrackerConfig(), [_at(x, y, 2.0, 0.7, cls)], CAMERA_XY)
    tan = (y - CAMERA_XY[1]) / (x - CAMERA_XY[0])
    assert std[0, 1] == pytest.approx(math.hypot(tan * 2.0, ranging_floor_std_m(cls)))
    across = _across_line_of_sight_std(x, y, std[0], cov[0])
    assert across == pytest.approx(ranging_floor_std_m(cls) * math.cos(math.atan(tan)),
                                   rel=0.05)
    assert ranging_floor_std_m('Cyclist') >= 0.15 and ranging_floor_std_m('Car') >= 0.3


def test_lead_car_with_sharp_lateral_sigma_and_rare_outliers_keeps_one_track():
    """A car 30 m ahead in the path, reported lateral sigma 0.15 m (less than ranging
    ever gives a car), 10 % of lateral errors 1.2 m (ranging's held-out tails at 30-40 m).
    With 0.05 m across the line of sight each outlier split the track; with ranging's
    floor (0.36 m for a car) it survives them."""
    from safedrive_common.scenarios import Measurement as M
    from safedrive_tracker.core import make_tracker, STATE_TENTATIVE
    split_runs = 0
    for seed in range(10):
        rng = np.random.default_rng(seed)
        tracker = make_tracker(TrackerConfig())
        ids = set()
        for frame in range(60):
            lateral = rng.normal(0.0, 1.2 if rng.random() < 0.1 else 0.15)
            m = M('Car', 30.0 + rng.normal(0.0, 1.0), lateral, longitudinal_std_m=1.0,
                  lateral_std_m=0.15)
            for track in tracker.update(0.1 * frame, [m]):
                if track.state != STATE_TENTATIVE and track.missed_frames == 0:
                    ids.add(track.id)
        split_runs += len(ids) > 1
    assert split_runs <= 2
