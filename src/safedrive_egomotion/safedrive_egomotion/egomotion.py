# SPDX-License-Identifier: Apache-2.0
"""The visual ego-motion core: consecutive images -> forward speed, yaw rate, pitch.

Per frame (pure numpy/OpenCV, no ROS):
1. grey, halved `downscale_levels` times (the fit works in the processed pixels);
2. corners (Shi-Tomasi) in the older image's road region: below the far-distance row,
   inside a lateral corridor, outside the detections' boxes (moving road users);
3. pyramidal Lucas-Kanade into the newer image, kept when the backward track returns
   to within `max_forward_backward_px`;
4. a robust fit of the road-plane homography (plane_motion): chord distance, heading
   change, pitch and pitch change; the camera height gives the metric scale;
5. standstill when the median road flow is below `standstill_flow_px` (the tracking
   noise floor), else speed = distance / dt; invalid (no speed at all) when too little
   road supports the fit.
"""
from dataclasses import dataclass
import math

import cv2
import numpy as np

from safedrive_common.kitti import CAMERA_HEIGHT_M
from safedrive_egomotion.plane_motion import (apply_homography, fit_plane_motion,
                                              FitSettings, horizon_row, road_homography,
                                              road_points)

REASON_FIRST_FRAME = 'first frame: no previous image yet'
# Forward speeds tried when no previous motion predicts the next (start, after a gap).
SEARCH_SPEEDS_MPS = (0.0, 8.0, 16.0, 24.0, 32.0, 40.0, 50.0, 60.0)


@dataclass(frozen=True)
class EgoMotionConfig:
    camera_height_m: float = CAMERA_HEIGHT_M
    camera_height_std_m: float = 0.03   # load and tyre pressure change the mount height
    camera_pitch_rad: float = 0.0       # expected pitch to the road (KITTI: level mount)
    camera_pitch_std_rad: float = 0.0087  # body pitch under braking, load: about 0.5 deg
    pitch_change_std_rad: float = 0.005  # per frame, from bumps: about 0.3 degree
    camera_roll_rad: float = 0.0        # calibrated roll to the road about the optical axis
    camera_roll_std_rad: float = 0.02   # road cross-slope (2.5 %) and body roll: ~1 degree
    downscale_levels: int = 1           # image halved this often (pyrDown) before use
    road_max_distance_m: float = 30.0   # farther road moves too little to measure
    road_min_distance_m: float = 3.0    # nearer: a hood or bumper may be in view
    road_half_width_m: float = 8.0      # lateral corridor: road, kerbs, pavement
    box_margin_px: float = 8.0          # detections' boxes grown by this [camera px]
    max_features: int = 300
    feature_quality: float = 0.001      # Shi-Tomasi, relative: low, as min_texture is the
    #                                     absolute floor (one truck edge must not set it)
    min_feature_distance_px: int = 6    # [processed px]
    min_texture: float = 1e-3           # LK minEigThreshold: below it a corner is too flat
    lk_window_px: int = 21              # [processed px]
    lk_levels: int = 3
    max_forward_backward_px: float = 0.3  # [processed px]
    noise_px: float = 0.3               # tracking noise of one point, 1 sigma [proc. px]
    min_inliers: int = 25
    min_inlier_fraction: float = 0.4
    max_speed_std_mps: float = 1.0      # beyond it the estimate is useless for danger
    standstill_flow_px: float = 0.15    # median road flow below it: stopped [camera px]
    max_dt_s: float = 0.5               # older image farther back: no estimate
    max_speed_mps: float = 70.0
    max_acceleration_mps2: float = 10.0  # 1 g: no car speeds up or brakes harder
    reversal_min_speed_mps: float = 0.3  # forward <-> reverse needs a standstill between
    direction_memory_s: float = 2.0     # ... unless nothing valid was seen for this long


def validate_config(config):
    """Raise ValueError naming the field when a value cannot work."""
    positive = ('camera_height_m', 'road_max_distance_m', 'road_half_width_m',
                'lk_window_px', 'noise_px', 'max_speed_std_mps', 'max_dt_s',
                'max_speed_mps', 'standstill_flow_px', 'max_forward_backward_px',
                'camera_pitch_std_rad', 'pitch_change_std_rad', 'max_acceleration_mps2',
                'camera_roll_std_rad', 'reversal_min_speed_mps', 'direction_memory_s')
    for name in positive:
        if not getattr(config, name) > 0:
            raise ValueError(f'{name} = {getattr(config, name)}; expected > 0')
    if config.downscale_levels not in (0, 1, 2, 3):
        raise ValueError(f'downscale_levels = {config.downscale_levels}; expected 0..3')
    if not 0 <= config.road_min_distance_m < config.road_max_distance_m:
        raise ValueError(f'road_min_distance_m = {config.road_min_distance_m}; expected '
                         f'0 <= it < road_max_distance_m = {config.road_max_distance_m}')
    if config.max_features < 10 or config.min_inliers < 5:
        raise ValueError('max_features must be >= 10 and min_inliers >= 5')
    if not 0 < config.min_inlier_fraction <= 1:
        raise ValueError(f'min_inlier_fraction = {config.min_inlier_fraction}; expected '
                         '0 < it <= 1')
    if abs(config.camera_pitch_rad) > 0.5:
        raise ValueError(f'camera_pitch_rad = {config.camera_pitch_rad}; expected |it| '
                         '<= 0.5 rad (a road camera looks roughly level)')


@dataclass
class EgoMotionEstimate:
    """The motion between the previous image and this one (stamped with this one)."""

    stamp_s: float
    valid: bool
    reason: str = ''               # why not valid
    standstill: bool = False
    speed_mps: float = math.nan
    speed_std_mps: float = math.nan
    yaw_rate_radps: float = math.nan
    yaw_rate_std_radps: float = math.nan
    pitch_rad: float = math.nan    # camera pitch to the road at this (the newer) image
    pitch_std_rad: float = math.nan
    inliers: int = 0
    features: int = 0              # tracked road features the fit saw
    dt_s: float = math.nan
    median_flow_px: float = math.nan   # of the inliers, in camera pixels


def camera_matrix(P):
    """K (3x3) of a 3x4 projection matrix, checked to be a usable pinhole."""
    P = np.asarray(P, float)
    if P.shape != (3, 4) or not np.all(np.isfinite(P)):
        raise ValueError(f'P: expected a finite 3x4 projection matrix, got shape {P.shape}')
    K = P[:, :3].copy()
    if not (K[0, 0] > 0 and K[1, 1] > 0 and K[2, 2] > 0) or np.any(np.abs(K[1:, 0]) > 1e-9) \
            or abs(K[2, 1]) > 1e-9:
        raise ValueError('P: the left 3x3 block is not an upper-triangular camera matrix '
                         'with positive focal lengths (expected a rectified camera)')
    return K / K[2, 2]


def processing_intrinsics(K, levels):
    """K of the image halved `levels` times by cv2.pyrDown (pixel 2i -> pixel i)."""
    S = np.diag([0.5 ** levels, 0.5 ** levels, 1.0])
    return S @ K


def to_grey(image):
    image = np.asarray(image)
    if image.dtype != np.uint8 or image.ndim not in (2, 3) or (
            image.ndim == 3 and image.shape[2] != 3):
        raise ValueError(f'image: expected (H, W) or (H, W, 3) uint8, got {image.shape} '
                         f'{image.dtype}')
    return image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)


class EgoMotionEstimator:
    """Feed images in order with `update`; each returns an EgoMotionEstimate."""

    def __init__(self, K, image_size, config=EgoMotionConfig()):
        validate_config(config)
        self.config = config
        self.K = np.asarray(K, float)
        self.image_size = (int(image_size[0]), int(image_size[1]))   # (width, height)
        self.size = self.image_size
        for _ in range(config.downscale_levels):
            self.size = ((self.size[0] + 1) // 2, (self.size[1] + 1) // 2)
        if min(self.size) < 16:
            raise ValueError(f'image_size {self.image_size}: too small for '
                             f'downscale_levels = {config.downscale_levels}')
        self.pixel = 2 ** config.downscale_levels   # camera pixels per processed pixel
        self.Ks = processing_intrinsics(self.K, config.downscale_levels)
        self._previous = None     # (grey, stamp_s)
        self._pitch = config.camera_pitch_rad
        self._start = None        # (last fit's parameters, its dt): predicts the next
        self._last_homography = None
        self._last_valid = None   # (stamp_s, speed_mps, speed_std_mps)
        self._direction = None    # (stamp_s, +1 forward / -1 reverse) of the last motion
        criteria = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 20, 0.01)
        self._lk = dict(winSize=(config.lk_window_px, config.lk_window_px),
                        maxLevel=config.lk_levels, minEigThreshold=config.min_texture,
                        criteria=criteria)
        # After warping by a predicted motion the residual flow is a few pixels: one
        # pyramid level is enough (and half the cost).
        self._lk_predicted = dict(self._lk, maxLevel=min(1, config.lk_levels))

    def reset(self):
        self._previous, self._start, self._last_valid = None, None, None
        self._direction = None
        self._pitch = self.config.camera_pitch_rad

    def _prepare(self, image):
        grey = to_grey(image)
        if (grey.shape[1], grey.shape[0]) != self.image_size:
            raise ValueError(f'image: {grey.shape[1]}x{grey.shape[0]}, but the camera model '
                             f'is for {self.image_size[0]}x{self.image_size[1]}')
        for _ in range(self.config.downscale_levels):
            grey = cv2.pyrDown(grey)
        return grey

    def road_mask(self, boxes=None):
        """uint8 mask (processed size) of where road features are looked for."""
        c = self.config
        width, height = self.size
        rows = np.arange(height, dtype=float)
        columns = np.arange(width, dtype=float)
        horizon = horizon_row(self.Ks, self._pitch)
        focal = self.Ks[1, 1]
        far = horizon + focal * c.camera_height_m / c.road_max_distance_m
        near = horizon + focal * c.camera_height_m / max(c.road_min_distance_m, 1e-3)
        below = np.clip(rows - horizon, 0, None)
        # Lateral corridor: |x| < half width on the road at each row (level-camera form).
        half_px = c.road_half_width_m * below * self.Ks[0, 0] / (focal * c.camera_height_m)
        inside = (np.abs(columns[None, :] - self.Ks[0, 2]) < half_px[:, None]) \
            & ((rows > far) & (rows < near))[:, None]
        mask = inside.astype(np.uint8) * 255
        for x1, y1, x2, y2 in ([] if boxes is None else np.asarray(boxes, float).reshape(-1, 4)):
            if not np.all(np.isfinite([x1, y1, x2, y2])):
                continue
            m = c.box_margin_px
            a = (max(0, int((x1 - m) / self.pixel)), max(0, int((y1 - m) / self.pixel)))
            b = (min(width - 1, int(math.ceil((x2 + m) / self.pixel))),
                 min(height - 1, int(math.ceil((y2 + m) / self.pixel))))
            if a[0] <= b[0] and a[1] <= b[1]:
                mask[a[1]:b[1] + 1, a[0]:b[0] + 1] = 0
        return mask

    def corners(self, older, mask):
        c = self.config
        corners = cv2.goodFeaturesToTrack(older, c.max_features, c.feature_quality,
                                          c.min_feature_distance_px, mask=mask, blockSize=5)
        return np.empty((0, 2), np.float32) if corners is None \
            else corners.reshape(-1, 2).astype(np.float32)

    def track(self, older, newer, mask, prediction=None, corners=None):
        """(older points, newer points) of corners tracked both ways, processed pixels.

        prediction: a homography from the older to the newer image (the last motion).
        The older image is warped by it first, so Lucas-Kanade only has to find a small,
        nearly translational residual: tracked unwarped, the near road's strong scale
        change between frames biases the windows.
        """
        c = self.config
        corners = self.corners(older, mask) if corners is None else corners
        if len(corners) < 3:
            return np.empty((0, 2)), np.empty((0, 2))
        if prediction is None:
            source, start = older, corners
        else:
            source = cv2.warpPerspective(older, prediction, self.size, flags=cv2.INTER_LINEAR)
            start = apply_homography(prediction, corners).astype(np.float32)
            inside = np.all(np.isfinite(start), axis=1) & (start[:, 0] >= 0) \
                & (start[:, 1] >= 0) & (start[:, 0] < self.size[0] - 1) \
                & (start[:, 1] < self.size[1] - 1)
            corners, start = corners[inside], start[inside]
            if len(corners) < 3:
                return np.empty((0, 2)), np.empty((0, 2))
        lk = self._lk if prediction is None else self._lk_predicted
        forward, status, _ = cv2.calcOpticalFlowPyrLK(source, newer, start, start.copy(),
                                                      flags=cv2.OPTFLOW_USE_INITIAL_FLOW,
                                                      **lk)
        # Backwards from where it landed; a track that does not return is unreliable.
        back, status_back, _ = cv2.calcOpticalFlowPyrLK(newer, source, forward, start.copy(),
                                                        flags=cv2.OPTFLOW_USE_INITIAL_FLOW,
                                                        **lk)
        error = np.linalg.norm((back - start).reshape(-1, 2), axis=1)
        keep = (status.ravel() == 1) & (status_back.ravel() == 1) \
            & (error < c.max_forward_backward_px)
        return corners[keep].astype(float), forward.reshape(-1, 2)[keep].astype(float)

    def update(self, image, stamp_s, boxes=None):
        """Motion from the previous image to `image` (boxes: detections in the previous
        image, camera pixels (N, 4) x1 y1 x2 y2, masked out of the road)."""
        grey = self._prepare(image)
        previous, self._previous = self._previous, (grey, float(stamp_s))
        if previous is None:
            return EgoMotionEstimate(stamp_s, False, REASON_FIRST_FRAME)
        dt = float(stamp_s) - previous[1]
        if not 0 < dt <= self.config.max_dt_s:
            self._start = None
            return EgoMotionEstimate(stamp_s, False, f'{dt:.3f} s since the previous image; '
                                     f'expected 0 < dt <= {self.config.max_dt_s} s', dt_s=dt)
        mask = self.road_mask(boxes)
        prediction = None
        if self._start is not None:
            # The last motion, rescaled to this interval, predicts this one.
            ratio = dt / self._start[1]
            distance, yaw, _, _, roll = self._start[0]
            prediction = road_homography(self.Ks, self.config.camera_height_m,
                                         distance * ratio, yaw * ratio, self._pitch, 0.0,
                                         roll)
        if prediction is not None:
            older, newer = self.track(previous[0], grey, mask, prediction)
        else:
            older, newer = self._search(previous[0], grey, mask, dt)
            if len(older) >= self.config.min_inliers:
                # A first fit, then track again warped by it.
                first = self._estimate(older, newer, stamp_s, dt, remember=False)
                if first.valid:
                    older, newer = self.track(previous[0], grey, mask, self._last_homography)
        return self._estimate(older, newer, stamp_s, dt)

    def _search(self, older, newer, mask, dt):
        """Tracks under the best of a few speed hypotheses, when no motion predicts this one.

        At highway speed the near road moves farther than the pyramid can follow, so each
        hypothesis (straight ahead at SEARCH_SPEEDS_MPS) warps the older image first; the
        one that tracks the most corners wins.
        """
        best = (np.empty((0, 2)), np.empty((0, 2)))
        corners = self.corners(older, mask)
        speeds = [v for v in SEARCH_SPEEDS_MPS if v <= self.config.max_speed_mps]
        if self._last_valid is not None:   # the last speed seen is the likeliest
            speeds.sort(key=lambda v: abs(v - self._last_valid[1]))
        for speed in speeds:
            prediction = None if speed == 0 else road_homography(
                self.Ks, self.config.camera_height_m, speed * dt, 0.0, self._pitch, 0.0)
            tracked = self.track(older, newer, mask, prediction, corners)
            if len(tracked[0]) > len(best[0]):
                best = tracked
            if len(best[0]) >= 0.8 * len(corners):
                break
        return best

    def _estimate(self, older, newer, stamp_s, dt, remember=True):
        c = self.config
        result = EgoMotionEstimate(stamp_s, False, features=len(older), dt_s=dt)
        if len(older) < c.min_inliers:
            self._start = None
            result.reason = (f'{len(older)} road features tracked; at least {c.min_inliers} '
                             'needed (too little road texture in view)')
            return result
        # The pitch prior stays anchored at the mount's calibration: chained from frame
        # to frame it would random-walk while the car is slow and pitch unobservable.
        settings = FitSettings(noise_px=c.noise_px, pitch_prior_rad=c.camera_pitch_rad,
                               pitch_prior_std_rad=c.camera_pitch_std_rad,
                               pitch_change_std_rad=c.pitch_change_std_rad,
                               roll_prior_rad=c.camera_roll_rad,
                               roll_prior_std_rad=c.camera_roll_std_rad)
        fit = fit_plane_motion(self.Ks, c.camera_height_m, older, newer, settings,
                               start=None)
        inliers = int(np.count_nonzero(fit.inliers))
        result.inliers = inliers
        result.median_flow_px = float(np.median(fit.flow_px[fit.inliers]) * self.pixel) \
            if inliers else math.nan
        variance = np.diag(fit.covariance)
        speed = fit.distance_m / dt
        # The height's own uncertainty scales the whole estimate.
        speed_std = math.sqrt(max(variance[0], 0) / dt ** 2
                              + (speed * c.camera_height_std_m / c.camera_height_m) ** 2) \
            if np.isfinite(variance[0]) else math.inf
        problem = None
        if inliers < c.min_inliers or inliers < c.min_inlier_fraction * len(older):
            problem = (f'{inliers} of {len(older)} road features fit one road-plane motion; '
                       f'needed {c.min_inliers} and {c.min_inlier_fraction:.0%}')
        elif not np.all(np.isfinite(fit.parameters)) or not np.all(np.isfinite(variance)):
            problem = 'the road-plane fit did not converge'
        elif speed_std > c.max_speed_std_mps:
            problem = (f'speed too uncertain: sigma {speed_std:.2f} m/s > '
                       f'{c.max_speed_std_mps} m/s')
        elif abs(speed) > c.max_speed_mps:
            problem = f'implausible speed {speed:.1f} m/s'
        elif remember and self._last_valid is not None \
                and stamp_s - self._last_valid[0] <= c.max_dt_s:
            # Physics gate: a jump no car can make means the features followed something
            # else (a large vehicle beside, a wrong lock) or the last estimate did.
            elapsed = stamp_s - self._last_valid[0]
            allowed = c.max_acceleration_mps2 * elapsed + 3 * math.hypot(
                speed_std, self._last_valid[2])
            if abs(speed - self._last_valid[1]) > allowed:
                problem = (f'implausible acceleration: {self._last_valid[1]:.2f} -> '
                           f'{speed:.2f} m/s in {elapsed:.2f} s')
        if problem is None and remember and self._direction is not None \
                and stamp_s - self._direction[0] <= c.direction_memory_s \
                and speed * self._direction[1] < 0 and abs(speed) > c.reversal_min_speed_mps:
            # A car changes between forward and reverse only through a standstill (a gear
            # change); a reversal seen without one is the features following a vehicle.
            problem = (f'direction reversal without standstill: {speed:.2f} m/s after '
                       f'moving {"forward" if self._direction[1] > 0 else "backward"}')
        if problem is not None:
            self._start = None
            result.reason = problem
            return result
        self._last_homography = road_homography(self.Ks, c.camera_height_m, *fit.parameters)
        if not remember:
            result.valid = True
            return result
        self._start = (fit.parameters.copy(), dt)
        self._last_valid = (stamp_s, speed, speed_std)
        result.valid = True
        result.pitch_rad = fit.pitch_rad + fit.pitch_change_rad
        result.pitch_std_rad = math.sqrt(variance[2] + variance[3])
        self._pitch = result.pitch_rad
        result.standstill = result.median_flow_px < c.standstill_flow_px
        if result.standstill:
            self._direction = None
        elif abs(speed) > c.reversal_min_speed_mps:
            self._direction = (stamp_s, 1 if speed > 0 else -1)
        if result.standstill:
            result.speed_mps, result.yaw_rate_radps = 0.0, 0.0
            result.speed_std_mps = math.hypot(speed_std, speed)
            result.yaw_rate_std_radps = math.hypot(math.sqrt(variance[1]),
                                                   fit.yaw_rad) / dt
        else:
            result.speed_mps, result.speed_std_mps = speed, speed_std
            result.yaw_rate_radps = fit.yaw_rad / dt
            result.yaw_rate_std_radps = math.sqrt(variance[1]) / dt
        return result


def road_distance_m(K, height_m, pitch_rad, pixels):
    """Forward road distance [m] of pixels (for diagnostics and plots)."""
    return road_points(K, height_m, pitch_rad, np.asarray(pixels, float))[:, 1]
