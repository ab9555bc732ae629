# SPDX-License-Identifier: Apache-2.0
"""Closing acceleration per track, with its uncertainty, from the tracked closing speed.

The tracker is a constant-velocity filter, so a braking lead car shows up as a closing
speed that keeps rising. Its rate of change over `window_s` is
a = (c(t) - c(t - window)) / window, and its 1-sigma is
sqrt(sigma_c(t)^2 + sigma_c(t - window)^2) / window from the tracker's own velocity
uncertainty at both ends. The filter's errors at the two instants are positively
correlated, so this sum over-states the difference's variance: a conservative sigma, which
is what a significance test wants. It works at any range: far away the tracker's sigma is
large and so is sigma_a; the decision of when a is significant is left to the caller
(fcw.py, one confidence per level).
"""
from collections import deque
from dataclasses import dataclass
import math

import numpy as np


class ClosingAcceleration:
    def __init__(self, window_s, noise_floor_mps2, limit_mps2, min_fraction=0.8):
        self.window_s = window_s
        self.noise_floor_mps2 = noise_floor_mps2
        self.limit_mps2 = limit_mps2
        self.min_fraction = min_fraction    # shortest usable span, as a share of window_s
        self._tracks = {}

    def reset(self):
        self._tracks.clear()

    def update(self, stamp_s, closing_by_track):
        """Add {track_id: (closing m/s, std m/s) or None}; return {id: (a, sigma_a)}.

        a > 0: the gap closes faster and faster. sigma_a is inf while the history is too
        short. None (velocity not known well enough yet) restarts that track's history.
        Tracks not in this frame are forgotten, so a reused id starts fresh.
        """
        for track_id in list(self._tracks):
            if track_id not in closing_by_track:
                del self._tracks[track_id]
        result = {}
        for track_id, sample in closing_by_track.items():
            if sample is None:
                self._tracks.pop(track_id, None)
                result[track_id] = (0.0, math.inf)
                continue
            history = self._tracks.setdefault(track_id, deque())
            result[track_id] = self._update_track(history, stamp_s, *sample)
        return result

    def _update_track(self, history, stamp_s, closing, std):
        history.append((stamp_s, closing, std))
        while len(history) > 1 and history[1][0] <= stamp_s - self.window_s + 1e-6:
            history.popleft()          # keep one sample at or before the window start
        then_s, then_closing, then_std = history[0]
        span = stamp_s - then_s
        if span < self.min_fraction * self.window_s:
            return 0.0, math.inf
        accel = (closing - then_closing) / span
        sigma = max(math.hypot(std, then_std) / span, self.noise_floor_mps2)
        return float(max(min(accel, self.limit_mps2), -self.limit_mps2)), float(sigma)


class RangeFit:
    """Closing speed and acceleration per track from its own range measurements.

    The tracker's velocity rests on a constant-velocity filter tuned for hard braking
    (large process noise), so its closing-speed sigma stays near 1 m/s even for a steady
    approach. The measurements of the last `window_s` (each with the sigma ranging
    reports) fitted by weighted least squares give a second, honest estimate:
    x(t) = x0 - c t - a t^2 / 2 (c closing speed now, a closing acceleration). The
    quadratic term is kept only when it is significant (beyond `model_sigma` of its own
    sigma); otherwise the straight line's c and sigma_c are used (a steady approach: far
    smaller sigma), and the quadratic's a and sigma_a still go to the caller for its own
    test. Points off the first fit by more than `outlier_sigma` are dropped once (heavy-
    tailed ranging errors). The lateral positions (with their sigma) get a straight line:
    the lateral velocity and its sigma. Measurements without a sigma are not used.

    Braking onset (a matched filter): over the longer `onset_window_s` the ranges are also
    fitted with x = x0 - c t - a (t - t0)^2 / 2 after an onset t0 (constant speed before),
    for every frame time t0 of the window; the t0 with the largest a / sigma_a wins. The
    search over onsets finds a large a / sigma_a by chance on a steady lead, so the result
    counts only beyond `onset_sigma`; then its a, sigma_a and closing speed now are the
    estimate (RangeFitResult.onset_s set). A per-object range bias, constant over the run,
    goes into x0 and hides nothing; so the fits' sigma is scaled by the scatter of their
    own residuals (reduced chi^2, at least `min_noise_share` of the reported variance),
    which measures the per-frame part of the reported sigma.
    """

    def __init__(self, window_s, min_points=6, min_span_s=0.6, model_sigma=2.0,
                 outlier_sigma=3.0, onset_window_s=0.0, onset_sigma=3.0,
                 min_noise_share=1.0, onset_min_after_s=0.3):
        self.window_s = window_s
        self.min_points = min_points
        self.min_span_s = min_span_s
        self.model_sigma = model_sigma
        self.outlier_sigma = outlier_sigma
        self.onset_window_s = onset_window_s       # 0: no onset search
        self.onset_sigma = onset_sigma
        self.min_noise_share = min_noise_share     # 1: the reported sigma as it is
        self.onset_min_after_s = onset_min_after_s
        self._tracks = {}

    def reset(self):
        self._tracks.clear()

    def update(self, stamp_s, samples):
        """{track_id: (range, sigma, lateral, sigma) measured this frame [m], or None};
        return {track_id: RangeFitResult or None}."""
        for track_id in list(self._tracks):
            if track_id not in samples:
                del self._tracks[track_id]
        result = {}
        for track_id, sample in samples.items():
            history = self._tracks.setdefault(track_id, deque())
            if sample is not None:
                history.append((stamp_s,) + tuple(sample))
            keep_s = max(self.window_s, self.onset_window_s)
            while history and history[0][0] < stamp_s - keep_s - 1e-6:
                history.popleft()
            recent = [h for h in history if h[0] >= stamp_s - self.window_s - 1e-6]
            fit = self._fit(recent, stamp_s)
            if fit is not None and self.onset_window_s > 0.0:
                onset = self._onset(history, stamp_s)
                if onset is not None:
                    fit.onset_s, fit.accel_mps2, fit.accel_std_mps2, closing = onset
                    fit.closing_mps, fit.closing_std_mps = closing
            result[track_id] = fit
        return result

    def _noise_scale(self, residual, sigma, parameters):
        """sqrt(reduced chi^2) of a fit, at least sqrt(min_noise_share); 1 when off."""
        dof = len(residual) - parameters
        if self.min_noise_share >= 1.0 or dof < 4:
            return 1.0
        chi2 = float(np.sum((residual / sigma) ** 2)) / dof
        return math.sqrt(min(max(chi2, self.min_noise_share), 1.0 / self.min_noise_share))

    def _onset(self, history, stamp_s):
        """(onset time rel. now, a, sigma_a, (closing now, sigma)) of the best braking
        onset, or None when none is beyond onset_sigma."""
        if len(history) < 2 * self.min_points:
            return None
        t, x, sigma = (np.array(v, float) for v in list(zip(*history))[:3])
        t = t - stamp_s
        line = _weighted_fit(t, x, sigma, 2)
        if line is None:
            return None
        residual = x - np.polyval(line[0][::-1], t)
        keep = np.abs(residual) <= self.outlier_sigma * sigma * self._noise_scale(
            residual, sigma, 2)
        t, x, sigma = t[keep], x[keep], sigma[keep]
        best = None
        for t0 in t[(t <= -self.onset_min_after_s + 1e-6) & (t > t.min() + 0.3)]:
            after = np.maximum(t - t0, 0.0)
            design = np.column_stack([np.ones_like(t), t, -0.5 * after ** 2]) / sigma[:, None]
            normal = design.T @ design
            if np.linalg.cond(normal) > 1e12:
                continue
            cov = np.linalg.inv(normal)
            coef = cov @ design.T @ (x / sigma)
            model = np.column_stack([np.ones_like(t), t, -0.5 * after ** 2]) @ coef
            cov = cov * self._noise_scale(x - model, sigma, 3) ** 2
            z = coef[2] / math.sqrt(cov[2, 2])
            if best is None or z > best[0]:
                best = (z, t0, coef, cov)
        if best is None or best[0] < self.onset_sigma:
            return None
        _, t0, coef, cov = best
        # Closing now: -(dx/dt at 0) = -(c1 + a t0) with t0 < 0.
        grad = np.array([0.0, -1.0, -t0])
        closing = (float(-(coef[1] + coef[2] * t0)), float(math.sqrt(grad @ cov @ grad)))
        return float(t0), float(coef[2]), float(math.sqrt(cov[2, 2])), closing

    def _fit(self, history, stamp_s):
        if len(history) < self.min_points or history[-1][0] - history[0][0] < self.min_span_s:
            return None
        t, x, sigma, y, y_sigma = (np.array(v, float) for v in zip(*history))
        t = t - stamp_s
        lateral = None
        if np.all(np.isfinite(y_sigma)) and np.all(y_sigma > 0.0):
            lateral = _weighted_fit(t, y, y_sigma, 2)
            if lateral is not None:
                # Lateral errors are heavy-tailed too (held-out: 4-16 % beyond 3 sigma):
                # drop the points off the line by more than outlier_sigma, once.
                inside = np.abs(y - np.polyval(lateral[0][::-1], t)) \
                    <= self.outlier_sigma * y_sigma
                if self.min_points <= inside.sum() < len(t):
                    lateral = _weighted_fit(t[inside], y[inside], y_sigma[inside], 2)
                if lateral is not None and inside.sum() >= self.min_points:
                    # Never more certain than the residual scatter says (tail points
                    # inside the 3-sigma cut widen it): sigma x max(1, sqrt(chi^2 / dof)).
                    res = y[inside] - np.polyval(lateral[0][::-1], t[inside])
                    chi2 = float(np.sum((res / y_sigma[inside]) ** 2)) / max(
                        int(inside.sum()) - 2, 1)
                    lateral = lateral[0], lateral[1] * max(chi2, 1.0)
        keep = np.ones(len(t), bool)
        for _ in range(2):
            fit = _weighted_fit(t[keep], x[keep], sigma[keep], 3)
            if fit is None:
                return None
            residual = x - np.polyval(fit[0][::-1], t)
            new_keep = np.abs(residual) <= self.outlier_sigma * sigma
            if new_keep.sum() < self.min_points or (new_keep == keep).all():
                break
            keep = new_keep
        quad = _weighted_fit(t[keep], x[keep], sigma[keep], 3)
        line = _weighted_fit(t[keep], x[keep], sigma[keep], 2)
        if quad is None or line is None:
            return None
        (q, q_cov), (p, p_cov) = quad, line
        accel, accel_std = -2.0 * q[2], 2.0 * math.sqrt(q_cov[2, 2])
        if abs(accel) > self.model_sigma * accel_std:
            (c0, c1), cov = q[:2], q_cov
        else:
            (c0, c1), cov = p, p_cov
        lateral_m, lateral_std = math.nan, math.inf
        lateral_speed, lateral_speed_std = math.nan, math.inf
        if lateral is not None:
            lateral_m, lateral_std = lateral[0][0], math.sqrt(lateral[1][0, 0])
            lateral_speed, lateral_speed_std = lateral[0][1], math.sqrt(lateral[1][1, 1])
        return RangeFitResult(
            float(c0), float(math.sqrt(cov[0, 0])), float(-c1), float(math.sqrt(cov[1, 1])),
            float(accel), float(accel_std), float(lateral_m), float(lateral_std),
            float(lateral_speed), float(lateral_speed_std))


@dataclass
class RangeFitResult:
    """The fit's values now (t = 0) and their 1-sigma."""

    gap_m: float
    gap_std_m: float
    closing_mps: float
    closing_std_mps: float
    accel_mps2: float             # closing acceleration (positive: closing faster)
    accel_std_mps2: float
    lateral_m: float              # nan when the lateral positions had no sigma
    lateral_std_m: float
    lateral_speed_mps: float
    lateral_speed_std_mps: float
    onset_s: float = math.nan     # braking onset found (rel. now, < 0); nan: none


def _weighted_fit(t, x, sigma, terms):
    """Coefficients (c0, c1, c2...) of x = c0 + c1 t + c2 t^2 and their covariance."""
    if len(t) < terms + 2:
        return None
    design = np.vander(t, terms, increasing=True) / sigma[:, None]
    normal = design.T @ design
    if np.linalg.cond(normal) > 1e12:
        return None
    covariance = np.linalg.inv(normal)
    return covariance @ design.T @ (x / sigma), covariance
