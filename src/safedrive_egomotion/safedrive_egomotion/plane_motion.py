# SPDX-License-Identifier: Apache-2.0
"""The road plane seen from a camera that moves over it: homography and robust fit.

Road frame of the older image: origin at the camera, x right, y down (normal to the road),
z forward along the road; the road is y = h (h: camera height). The camera is pitched by
theta (positive looking down) and rolled by phi about its optical axis (road cross-slope,
body roll): camera coordinates X_c = Rx(theta) Rz(phi) X_road. Between the two
images the car drives a chord of length d, heading change psi (positive left, REP 103),
and the camera pitch changes by delta (body pitch, bumps). The road then maps from the
older image to the newer by the plane-induced homography

    H = K (R + t n^T / h) K^-1,   R = C2 Ry(psi) C1^T,   t = -C2 Ry(psi) c,
    C1 = Rx(theta) Rz(phi),  C2 = Rx(theta + delta) Rz(phi),
    c = d (-sin(psi / 2), 0, cos(psi / 2)),  n = C1 (0, 1, 0)

(the camera moves along the chord of its arc). The metric scale comes from h alone.
"""
from dataclasses import dataclass

import numpy as np

PARAMETER_NAMES = ('distance_m', 'yaw_rad', 'pitch_rad', 'pitch_change_rad', 'roll_rad')


def rot_x(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_z(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rot_y(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def road_homography(K, height_m, distance_m, yaw_rad, pitch_rad, pitch_change_rad=0.0,
                    roll_rad=0.0, K_inv=None):
    """3x3 homography taking road pixels of the older image to the newer one."""
    K = np.asarray(K, float)
    roll = rot_z(roll_rad)
    older = rot_x(pitch_rad) @ roll
    after = rot_x(pitch_rad + pitch_change_rad) @ roll @ rot_y(yaw_rad)
    R = after @ older.T
    chord = distance_m * np.array([-np.sin(yaw_rad / 2), 0.0, np.cos(yaw_rad / 2)])
    t = -after @ chord
    n = older[:, 1]
    K_inv = np.linalg.inv(K) if K_inv is None else K_inv
    return K @ (R + np.outer(t, n) / height_m) @ K_inv


def apply_homography(H, points):
    """(N, 2) pixels -> (N, 2) pixels through H (NaN where the point maps to infinity)."""
    points = np.asarray(points, float).reshape(-1, 2)
    mapped = points @ H[:, :2].T + H[:, 2]
    with np.errstate(divide='ignore', invalid='ignore'):
        return mapped[:, :2] / mapped[:, 2:3]


def horizon_row(K, pitch_rad):
    """Image row of the road's vanishing line at the principal column."""
    return K[1, 2] - K[1, 1] * np.tan(pitch_rad)


def road_points(K, height_m, pitch_rad, pixels, roll_rad=0.0):
    """(N, 2) pixels -> (N, 2) road (x right, z forward) [m]; NaN at or above the horizon."""
    rays = np.column_stack([pixels, np.ones(len(pixels))]) @ np.linalg.inv(K).T
    rays = rays @ (rot_x(pitch_rad) @ rot_z(roll_rad))   # rows: the rays in the road frame
    with np.errstate(divide='ignore', invalid='ignore'):
        scale = np.where(rays[:, 1] > 1e-9, height_m / rays[:, 1], np.nan)
    return rays[:, [0, 2]] * scale[:, None]


@dataclass(frozen=True)
class FitSettings:
    noise_px: float = 0.5            # expected tracking noise of one point (1 sigma) [px]
    outlier_sigmas: float = 3.0      # residual beyond this many sigmas: not an inlier
    pitch_prior_rad: float = 0.0     # camera pitch to the road expected at the older image
    pitch_prior_std_rad: float = 0.02  # body pitch under braking or load: about 1 degree
    pitch_change_std_rad: float = 0.005  # between two frames (bumps): about 0.3 degree
    roll_prior_rad: float = 0.0
    roll_prior_std_rad: float = 0.02   # road cross-slope (2.5 %) and body roll: ~1 degree
    max_init_distance_m: float = 30.0  # points farther than this do not seed the fit
    iterations: int = 8


@dataclass
class PlaneMotionFit:
    parameters: np.ndarray        # PARAMETER_NAMES order
    covariance: np.ndarray        # 5x5, from the inliers' residual spread and the priors
    inliers: np.ndarray           # bool per point
    residual_std_px: float        # robust spread of the inliers' residuals
    flow_px: np.ndarray           # per-point flow magnitude [px]

    @property
    def distance_m(self):
        return float(self.parameters[0])

    @property
    def yaw_rad(self):
        return float(self.parameters[1])

    @property
    def pitch_rad(self):
        return float(self.parameters[2])

    @property
    def pitch_change_rad(self):
        return float(self.parameters[3])

    @property
    def roll_rad(self):
        return float(self.parameters[4])


def initial_guess(K, height_m, older, newer, settings):
    """Closed-form start: median per-point forward shift and heading change on the road.

    Each pair, read as a road point in both images at the prior pitch, gives its own
    distance (z1 - z2) and heading change ((x2 - x1) / z2); medians shrug off outliers.
    """
    pitch = settings.pitch_prior_rad
    road1, road2 = road_points(K, height_m, pitch, older), road_points(K, height_m, pitch,
                                                                       newer)
    usable = (np.isfinite(road1).all(axis=1) & np.isfinite(road2).all(axis=1)
              & (road1[:, 1] < settings.max_init_distance_m) & (road2[:, 1] > 0.5))
    if np.count_nonzero(usable) < 3:
        return np.array([0.0, 0.0, pitch, 0.0, settings.roll_prior_rad])
    road1, road2 = road1[usable], road2[usable]
    distance = float(np.median(road1[:, 1] - road2[:, 1]))
    yaw = float(np.median((road2[:, 0] - road1[:, 0]) / road2[:, 1]))
    return np.array([distance, yaw, pitch, 0.0, settings.roll_prior_rad])


def _residuals(K, height_m, parameters, older, newer):
    predicted = apply_homography(road_homography(K, height_m, *parameters), older)
    return (predicted - newer).ravel()


def _residuals_and_jacobian(K, height_m, parameters, older, newer):
    """Residuals (2N) and their Jacobian (2N x 4) by the chain rule through H.

    H's derivatives come from finite differences of the 3x3 matrix alone; the projection's
    derivative is analytic, so the per-point cost is one projection per parameter.
    """
    K_inv = np.linalg.inv(K)
    H = road_homography(K, height_m, *parameters, K_inv=K_inv)
    points = np.column_stack([older, np.ones(len(older))])
    mapped = points @ H.T
    with np.errstate(divide='ignore', invalid='ignore'):
        inverse_w = 1.0 / mapped[:, 2]
        projected = mapped[:, :2] * inverse_w[:, None]
    residual = (projected - newer).ravel()
    steps = (1e-4, 1e-6, 1e-6, 1e-6, 1e-6)
    J = np.empty((2 * len(older), len(steps)))
    for index, step in enumerate(steps):
        moved = parameters.copy()
        moved[index] += step
        dH = (road_homography(K, height_m, *moved, K_inv=K_inv) - H) / step
        d = points @ dH.T
        J[0::2, index] = (d[:, 0] - projected[:, 0] * d[:, 2]) * inverse_w
        J[1::2, index] = (d[:, 1] - projected[:, 1] * d[:, 2]) * inverse_w
    return residual, J


def fit_plane_motion(K, height_m, older, newer, settings=FitSettings(), start=None):
    """Robust (Cauchy-weighted Gauss-Newton) fit of the road homography to point pairs.

    older, newer: (N, 2) matching pixels. Priors on the pitch and its change keep the
    problem well posed when the points cover few rows. Returns a PlaneMotionFit.
    """
    older, newer = np.asarray(older, float), np.asarray(newer, float)
    parameters = initial_guess(K, height_m, older, newer, settings) if start is None \
        else np.asarray(start, float).copy()
    prior_mean = np.array([settings.pitch_prior_rad, 0.0, settings.roll_prior_rad])
    prior_std = np.array([settings.pitch_prior_std_rad, settings.pitch_change_std_rad,
                          settings.roll_prior_std_rad])
    scale = settings.noise_px
    for _ in range(settings.iterations):
        residual, J = _residuals_and_jacobian(K, height_m, parameters, older, newer)
        if not np.all(np.isfinite(residual)) or not np.all(np.isfinite(J)):
            residual = np.nan_to_num(residual, nan=1e6, posinf=1e6, neginf=-1e6)
            J = np.nan_to_num(J)
        # Cauchy weights per point (both coordinates share one weight).
        magnitude = np.hypot(residual[0::2], residual[1::2])
        spread = 1.4826 * np.median(magnitude) / 1.1774   # Rayleigh median -> sigma
        # Bounded: a mixture (road and a vehicle) must not inflate the scale until both
        # fit; 3 x the tracking noise still lets a slightly wrong start converge.
        scale = max(settings.noise_px, min(spread, 3 * settings.noise_px))
        weight = np.repeat(1.0 / (1.0 + (magnitude / (2.0 * scale)) ** 2), 2)
        normal = J.T @ (J * weight[:, None]) / scale ** 2
        gradient = J.T @ (weight * residual) / scale ** 2
        # Priors on pitch, pitch change and roll (indices 2-4) as pseudo-observations.
        normal[2:, 2:] += np.diag(1.0 / prior_std ** 2)
        gradient[2:] += (parameters[2:] - prior_mean) / prior_std ** 2
        try:
            step = np.linalg.solve(normal + 1e-9 * np.eye(len(gradient)), -gradient)
        except np.linalg.LinAlgError:
            break
        parameters = parameters + step
        if abs(step[0]) < 1e-5 and np.all(np.abs(step[1:]) < 1e-7):
            break
    residual = _residuals(K, height_m, parameters, older, newer)
    magnitude = np.hypot(residual[0::2], residual[1::2])
    magnitude = np.where(np.isfinite(magnitude), magnitude, np.inf)
    inliers = magnitude < settings.outlier_sigmas * scale
    covariance = np.full((len(parameters),) * 2, np.nan)
    residual_std = float('nan')
    if np.count_nonzero(inliers) >= 3:
        residual_std = max(float(np.sqrt(np.mean(magnitude[inliers] ** 2) / 2)), 1e-3)
        J = np.nan_to_num(_residuals_and_jacobian(K, height_m, parameters, older[inliers],
                                                  newer[inliers])[1])
        information = J.T @ J / residual_std ** 2
        information[2:, 2:] += np.diag(1.0 / prior_std ** 2)
        try:
            covariance = np.linalg.inv(information)
        except np.linalg.LinAlgError:
            pass
    flow = np.hypot(*(newer - older).T)
    return PlaneMotionFit(parameters=parameters, covariance=covariance, inliers=inliers,
                          residual_std_px=residual_std, flow_px=flow)
