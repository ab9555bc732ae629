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
from dataclasses import dataclass, field, replace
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
    counts only beyond `onset_sigma`; then its a, sigma_a and closing speed now come
    with the result (RangeFitResult.onset_*), for the caller to use (fcw.py). A
    per-object range bias, constant over the run, goes into x0 and hides nothing; so the
    fits' sigma is scaled by the scatter of their own residuals (reduced chi^2, at least
    `min_noise_share` of the reported variance), which measures the per-frame part of
    the reported sigma.

    Each new measurement is first checked against the track's last fit (_Track.add): a
    heavy-tail error at the newest point is kept out of every fit. The lateral position
    is carried from the newest point to now only by a significant slope (_lateral).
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
            track = self._tracks.setdefault(track_id, _Track())
            history = track.history
            if sample is not None:
                track.add(stamp_s, sample, self.outlier_sigma)
            keep_s = max(self.window_s, self.onset_window_s)
            while history and history[0][0] < stamp_s - keep_s - 1e-6:
                history.popleft()
            recent = [h for h in history if h[0] >= stamp_s - self.window_s - 1e-6]
            fit = self._fit(recent, stamp_s)
            track.last_fit = (stamp_s, fit)
            if fit is not None and self.onset_window_s > 0.0:
                inliers = self._line_inliers([h for h in history if h[5]], stamp_s)
                best = self._onset_search(inliers)
                steady = self._steady(inliers)
                if steady is not None:
                    fit = replace(fit, onset_z=math.inf if best is None else best[0],
                                  steady=steady)
                if best is not None and best[0] >= self.onset_sigma:
                    t0, accel, accel_std, (closing, closing_std) = _onset_values(best)
                    fit = replace(fit, onset_s=t0, onset_accel_mps2=accel,
                                  onset_accel_std_mps2=accel_std, onset_closing_mps=closing,
                                  onset_closing_std_mps=closing_std)
            result[track_id] = fit
        return result

    def _noise_scale(self, residual, sigma, parameters):
        """sqrt(reduced chi^2) of a fit, at least sqrt(min_noise_share); 1 when off."""
        dof = len(residual) - parameters
        if self.min_noise_share >= 1.0 or dof < 4:
            return 1.0
        chi2 = float(np.sum((residual / sigma) ** 2)) / dof
        return math.sqrt(min(max(chi2, self.min_noise_share), 1.0 / self.min_noise_share))

    def _line_inliers(self, history, stamp_s):
        """(span of the history [s], then t rel. now, x, sigma of the points within
        outlier_sigma of a straight line through them), or None with too few points.
        The steady-approach line and the onset search both start from these."""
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
        return t[-1] - t[0], t[keep], x[keep], sigma[keep]

    def _steady(self, inliers):
        """((gap, sigma), (closing, sigma)) now of a straight line through the ranges of
        onset_window_s (their _line_inliers), or None.

        For a steady approach this is the sharpest estimate there is: twice the window of
        the range fit gives 2.8 times smaller a closing-speed sigma (at the camera's near
        limit, 0.9 m per frame: 0.19 m/s instead of 0.54). Points off the line by more than
        outlier_sigma (of the residual-scaled sigma) are dropped, the sigma is scaled as the
        onset fit's. The caller uses it only while no braking shows (RangeFitResult.onset_z).
        """
        if inliers is None:
            return None
        span_s, t, x, sigma = inliers
        if span_s < 0.5 * self.onset_window_s or len(t) < 2 * self.min_points:
            return None
        line = _weighted_fit(t, x, sigma, 2)
        if line is None:
            return None
        coef, cov = line
        residual = x - np.polyval(coef[::-1], t)
        cov = cov * self._noise_scale(residual, sigma, 2) ** 2
        return ((float(coef[0]), float(math.sqrt(cov[0, 0]))),
                (float(-coef[1]), float(math.sqrt(cov[1, 1]))))

    def _noise_scales(self, residuals, sigma, parameters):
        """_noise_scale of each row of `residuals` (one fit per row)."""
        dof = residuals.shape[1] - parameters
        if self.min_noise_share >= 1.0 or dof < 4:
            return np.ones(residuals.shape[0])
        chi2 = np.sum((residuals / sigma[None, :]) ** 2, axis=1) / dof
        return np.sqrt(np.clip(chi2, self.min_noise_share, 1.0 / self.min_noise_share))

    def _onset_search(self, inliers):
        """(z = a / sigma_a, onset time rel. now, coefficients, covariance) of the best
        braking onset among the _line_inliers, or None when there is none to search."""
        if inliers is None:
            return None
        _, t, x, sigma = inliers
        if len(t) < 4:     # every point off the line (two clusters): nothing to fit
            return None
        # Every candidate onset at once (one 3x3 system per onset; a loop over ~25 onsets
        # cost most of the danger node's CPU).
        onsets = t[(t <= -self.onset_min_after_s + 1e-6) & (t > t.min() + 0.3)]
        if len(onsets) == 0:
            return None
        after = np.maximum(t[None, :] - onsets[:, None], 0.0)
        model = np.stack([np.ones_like(after), np.broadcast_to(t, after.shape),
                          -0.5 * after ** 2], axis=2)               # (onsets, points, 3)
        design = model / sigma[None, :, None]
        normal = np.einsum('kni,knj->kij', design, design)
        eigenvalues = np.linalg.eigvalsh(normal)
        usable = (eigenvalues[:, 0] > 0.0) & (eigenvalues[:, -1] <= 1e12 * eigenvalues[:, 0])
        if not usable.any():
            return None
        model, design, normal = model[usable], design[usable], normal[usable]
        onsets = onsets[usable]
        cov = np.linalg.inv(normal)
        coef = np.einsum('kij,knj,n->ki', cov, design, x / sigma)
        residual = x[None, :] - np.einsum('kni,ki->kn', model, coef)
        cov = cov * self._noise_scales(residual, sigma, 3)[:, None, None] ** 2
        z = coef[:, 2] / np.sqrt(cov[:, 2, 2])
        k = int(np.argmax(z))      # the first of equal ones, as a loop with '>' keeps
        return float(z[k]), float(onsets[k]), coef[k], cov[k]

    def _onset(self, history, stamp_s):
        """(onset time rel. now, a, sigma_a, (closing now, sigma)) of the best braking
        onset, or None when none is beyond onset_sigma."""
        best = self._onset_search(self._line_inliers(history, stamp_s))
        return None if best is None or best[0] < self.onset_sigma else _onset_values(best)

    def _fit(self, history, stamp_s):
        if len(history) < self.min_points or history[-1][0] - history[0][0] < self.min_span_s:
            return None
        t, x, sigma, y, y_sigma, x_ok, y_ok = (np.array(v, float) for v in zip(*history))
        t = t - stamp_s
        lateral = None
        y_ok = y_ok > 0.5
        if np.all(np.isfinite(y_sigma)) and np.all(y_sigma > 0.0) \
                and y_ok.sum() >= self.min_points:
            lateral = self._lateral(t[y_ok], y[y_ok], y_sigma[y_ok])
        t, x, sigma = t[x_ok > 0.5], x[x_ok > 0.5], sigma[x_ok > 0.5]
        if len(t) < self.min_points or t[-1] - t[0] < self.min_span_s:
            return None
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
            (lateral_m, lateral_std), (coef, lateral_cov) = lateral
            lateral_speed, lateral_speed_std = coef[1], math.sqrt(lateral_cov[1, 1])
        chosen = (q, q_cov) if abs(accel) > self.model_sigma * accel_std else (p, p_cov)
        return RangeFitResult(
            float(c0), float(math.sqrt(cov[0, 0])), float(-c1), float(math.sqrt(cov[1, 1])),
            float(accel), float(accel_std), float(lateral_m), float(lateral_std),
            float(lateral_speed), float(lateral_speed_std), range_model=chosen,
            lateral_model=None if lateral is None else lateral[1])

    def _lateral(self, t, y, y_sigma):
        """((lateral now, sigma), (line coefficients, covariance)) of the lateral positions,
        or None.

        Lateral errors are heavy-tailed too (held-out: 4-16 % beyond 3 sigma): points off
        the line by more than outlier_sigma are dropped, once, and the line is never more
        certain than its residual scatter says (tail points inside the cut widen it):
        sigma x max(1, sqrt(chi^2 / dof)). The position now is the line's value at the
        newest point, carried on to now only by a slope beyond model_sigma: a coasting
        track's position is not moved by a slope the data do not show (on the suite a
        parked car 2.2 m aside was carried 0.3 s into the path by an insignificant one).
        """
        line = _weighted_fit(t, y, y_sigma, 2)
        if line is None:
            return None
        inside = np.abs(y - np.polyval(line[0][::-1], t)) <= self.outlier_sigma * y_sigma
        if inside.sum() < self.min_points:
            return None
        if inside.sum() < len(t):
            line = _weighted_fit(t[inside], y[inside], y_sigma[inside], 2)
            if line is None:
                return None
        res = y[inside] - np.polyval(line[0][::-1], t[inside])
        chi2 = float(np.sum((res / y_sigma[inside]) ** 2)) / max(int(inside.sum()) - 2, 1)
        coef, cov = line[0], line[1] * max(chi2, 1.0)
        newest = float(t[inside].max())
        if abs(coef[1]) > self.model_sigma * math.sqrt(cov[1, 1]):
            newest = 0.0
        v = np.array([1.0, newest])
        return (float(v @ coef), float(math.sqrt(v @ cov @ v))), (coef, cov)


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
    # The onset fit's closing acceleration and closing speed now, with their sigma.
    onset_accel_mps2: float = math.nan
    onset_accel_std_mps2: float = math.inf
    onset_closing_mps: float = math.nan
    onset_closing_std_mps: float = math.inf
    # The best onset's a / sigma_a (also below onset_sigma; inf: no search) and the
    # straight line through the ranges of the onset window: ((gap, sigma), (closing,
    # sigma)), None when not fitted.
    onset_z: float = math.inf
    steady: tuple = field(default=None, compare=False)
    # (coefficients, covariance) of the range polynomial chosen and of the lateral line,
    # in time since this fit's stamp; None: not fitted.
    range_model: tuple = field(default=None, repr=False, compare=False)
    lateral_model: tuple = field(default=None, repr=False, compare=False)


class _Track:
    """One track's measurement history: (t, range, sigma, lateral, sigma, range ok,
    lateral ok), and the last fit.

    A new measurement that the track's own last fit predicts off by more than
    outlier_sigma (its sigma and the prediction's together) is kept out of the fits: a
    single heavy-tail error at the newest point would otherwise bend the fit to itself
    (the newest point has the most leverage; on the suite a size-cue range of 0.0 m for a
    car 3.7 m ahead read as braking at 10 m/s^2 in a queue, and a lateral error of 2.5 m
    put a parked car into the path). RESTART_OUTLIERS in a row off on the same side are
    a change of the object (a track taking over another one), not outliers: the history
    restarts from them (two in a row happen: the suite's lateral tails, 4 % of frames near
    the camera, gave two in a row beside a parked car).
    """

    RESTART_OUTLIERS = 3

    def __init__(self):
        self.history = deque()
        self.last_fit = None          # (stamp, RangeFitResult or None)
        self._off = [0, 0]            # consecutive outliers per axis, signed by their side

    def add(self, stamp_s, sample, outlier_sigma):
        x, x_sigma, y, y_sigma = sample
        ok = [True, True]
        if self.last_fit is not None and self.last_fit[1] is not None:
            dt = stamp_s - self.last_fit[0]
            fit = self.last_fit[1]
            for axis, (value, sigma, model) in enumerate(
                    ((x, x_sigma, fit.range_model), (y, y_sigma, fit.lateral_model))):
                z = _prediction_z(model, dt, value, sigma)
                if abs(z) <= outlier_sigma:
                    self._off[axis] = 0
                    continue
                side = 1 if z > 0.0 else -1
                run = self._off[axis] + side if self._off[axis] * side > 0 else side
                if abs(run) >= self.RESTART_OUTLIERS:
                    self._restart(axis, self.RESTART_OUTLIERS - 1)
                    self._off[axis] = 0
                else:
                    ok[axis] = False
                    self._off[axis] = run
        self.history.append((stamp_s, x, x_sigma, y, y_sigma, ok[0], ok[1]))

    def _restart(self, axis, newest):
        """Only the `newest` stored measurements (and the one being added) count on `axis`."""
        column = 5 + axis
        entries = list(self.history)
        for i, entry in enumerate(entries):
            flag = i >= len(entries) - newest
            entries[i] = entry[:column] + (flag,) + entry[column + 1:]
        self.history = deque(entries)


def _onset_values(best):
    """(onset time, a, sigma_a, (closing now, sigma)) of an _onset_search result."""
    _, t0, coef, cov = best
    # Closing now: -(dx/dt at 0) = -(c1 + a t0) with t0 < 0.
    grad = np.array([0.0, -1.0, -t0])
    closing = (float(-(coef[1] + coef[2] * t0)), float(math.sqrt(grad @ cov @ grad)))
    return float(t0), float(coef[2]), float(math.sqrt(cov[2, 2])), closing


def _prediction_z(model, dt, value, sigma):
    """(value - prediction) / its sigma for a polynomial model dt after its stamp; 0 when
    there is no model or no sigma."""
    if model is None or not (math.isfinite(value) and math.isfinite(sigma)):
        return 0.0
    coef, cov = model
    v = dt ** np.arange(len(coef))
    variance = sigma ** 2 + float(v @ cov @ v)
    return float((value - v @ coef) / math.sqrt(variance)) if variance > 0.0 else 0.0


def _weighted_fit(t, x, sigma, terms):
    """Coefficients (c0, c1, c2...) of x = c0 + c1 t + c2 t^2 and their covariance."""
    if len(t) < terms + 2:
        return None
    design = np.vander(t, terms, increasing=True) / sigma[:, None]
    normal = design.T @ design
    # 2-norm condition number of the symmetric normal matrix: its eigenvalue ratio (as
    # np.linalg.cond gives it, without an SVD).
    eigenvalues = np.linalg.eigvalsh(normal)
    if not eigenvalues[0] > 0.0 or eigenvalues[-1] / eigenvalues[0] > 1e12:
        return None
    covariance = np.linalg.inv(normal)
    return covariance @ design.T @ (x / sigma), covariance
